// The modes of orthonet-eval; each parses argv from index 2 (argv[1] is the mode).
#pragma once

namespace orthonet {

int OfflineCommand(int argc, char** argv);
int OpenEndedCommand(int argc, char** argv);
int SensorCommand(int argc, char** argv);
int ScenesCommand(int argc, char** argv);
int RgbdCommand(int argc, char** argv);
int TracksCommand(int argc, char** argv);
int SceneTrackCommand(int argc, char** argv);

}  // namespace orthonet
