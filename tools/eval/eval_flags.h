// Command-line helpers shared by the orthonet-eval modes: the flags that configure an encoder,
// and comma-separated lists.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "orthonet/core/encoders/encoder_factory.h"

namespace orthonet {

// The defaults of the tools: the daemon's defaults, with the shared MobileNet-v2 as the model.
EncoderSettings DefaultToolEncoderSettings();

// If `flag` is an encoder flag (a key of EncoderKeys() spelt as orthonetd's flag, --cnn-model,
// or an older name), applies it (reading its value with `value`) and returns true. Throws
// std::invalid_argument, with the key's message, for a bad value.
bool ParseEncoderFlag(const std::string& flag, const std::function<std::string()>& value,
                      EncoderSettings& settings);

// The flags of one mode, argv[2] on: `flag(name, value)` handles one, `value()` taking the next
// argument (std::invalid_argument when there is none). A handler that returns a code ends the
// parsing with it (--help: 0, an unknown flag: 2). Exceptions pass to the caller.
using FlagHandler = std::function<std::optional<int>(const std::string& name,
                                                     const std::function<std::string()>& value)>;
std::optional<int> ParseFlags(int argc, char** argv, const FlagHandler& flag);

// "a,b,c" -> {a, b, c} (empty items dropped).
std::vector<std::string> SplitList(const std::string& s);

// Usage lines for the encoder flags: every key of EncoderKeys() (encoder_keys.h) as the flag
// orthonetd takes for it (cnn_input: --cnn-input), with its help and the tools' default.
std::string EncoderFlagsUsage();

}  // namespace orthonet
