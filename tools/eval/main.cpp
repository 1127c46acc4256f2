// orthonet-eval: measures object descriptors and the learning agent on labelled datasets.
#include <iostream>
#include <string>

#include "eval_commands.h"

namespace {

constexpr const char* kUsage =
    R"(orthonet-eval: evaluate object descriptors and open-ended learning on a labelled dataset

usage:
  orthonet-eval offline --manifest FILE [options]      1-NN / k-NN on the train/test split
  orthonet-eval open-ended --manifest FILE [options]   the paper's simulated teacher
  orthonet-eval sensor --manifest FILE [options]       partial views, noise, stray points, few
                                                       examples, new categories
  orthonet-eval scenes [options]                       segmentation and recognition of whole
                                                       tabletop frames (mOSD)
  orthonet-eval rgbd --target HOST:PORT [options]    colour + depth crops through a live
                                                       orthonetd, split by instance
  orthonet-eval tracks --target HOST:PORT --manifest FILE [options]
                                                       tracks of partial views through a live
                                                       orthonetd, closed and open set
  orthonet-eval scene-track --target HOST:PORT [options]
                                                       objects followed over a moving camera's
                                                       frames (CLEAR-MOT counts)
  orthonet-eval MODE --help                            the options of a mode
)";

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "offline") return orthonet::OfflineCommand(argc, argv);
  if (mode == "open-ended") return orthonet::OpenEndedCommand(argc, argv);
  if (mode == "sensor") return orthonet::SensorCommand(argc, argv);
  if (mode == "scenes") return orthonet::ScenesCommand(argc, argv);
  if (mode == "rgbd") return orthonet::RgbdCommand(argc, argv);
  if (mode == "tracks") return orthonet::TracksCommand(argc, argv);
  if (mode == "scene-track") return orthonet::SceneTrackCommand(argc, argv);
  if (mode == "--help" || mode == "-h") {
    std::cout << kUsage;
    return 0;
  }
  std::cerr << (mode.empty() ? "orthonet-eval: no mode given\n\n"
                             : "orthonet-eval: unknown mode '" + mode + "'\n\n")
            << kUsage;
  return 2;
}
