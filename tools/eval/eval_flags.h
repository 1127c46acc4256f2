// Command-line helpers shared by the orthonet-eval modes: the flags that configure an encoder,
// and comma-separated lists.
#pragma once

#include <functional>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "orthonet/core/encoders/encoder_factory.h"
#include "orthonet/core/settings/setting_keys.h"

namespace orthonet {

// The defaults of the tools: the daemon's defaults, with the shared MobileNet-v2 as the model.
EncoderSettings DefaultToolEncoderSettings();

// If `flag` is an encoder flag (a key of EncoderKeys() spelt as orthonetd's flag, --cnn-model,
// or an older name), applies it (reading its value with `value`) and returns true. Throws
// std::invalid_argument, with the key's message, for a bad value.
bool ParseEncoderFlag(const std::string& flag, const std::function<std::string()>& value,
                      EncoderSettings& settings);

// A flag's number, read as orthonetd reads its keys' (settings::ParseNumber: the whole text, a
// number >= 0, so that "12abc" or "-1" is refused rather than read as 12 or a huge count); throws
// std::invalid_argument naming the flag, as the commands report a bad flag.
template <typename T>
T FlagNumber(const std::string& flag, const std::string& text) {
  T out{};
  if (Status s = settings::ParseNumber(flag, text, out); !s.ok()) {
    throw std::invalid_argument(s.message());
  }
  return out;
}

// The flags of one mode, argv[2] on: `flag(name, value)` handles one, `value()` taking the next
// argument (std::invalid_argument when there is none). A handler that returns a code ends the
// parsing with it (--help: 0, an unknown flag: 2). A std::invalid_argument from a handler (a
// missing value, a bad FlagNumber) ends it with `usage(its message)`.
using FlagHandler = std::function<std::optional<int>(const std::string& name,
                                                     const std::function<std::string()>& value)>;
std::optional<int> ParseFlags(int argc, char** argv, const FlagHandler& flag,
                              const std::function<int(const std::string&)>& usage);

// A bad command line of `mode`: "orthonet-eval MODE: ERROR", a blank line and the mode's usage on
// stderr; returns 2, the exit status for it.
int UsageError(const std::string& mode, const std::string& error, const std::string& usage);

// A tool's older name for a key, still accepted: --plane-voxel for scene_plane_voxel; a flag
// without a value gives the key `fixed_value` (--no-split-stacked: scene_split_stacked false).
struct FlagAlias {
  const char* flag;
  const char* key;
  const char* fixed_value = nullptr;
};

// If `flag` is one of `keys` spelt as orthonetd's flag, or one of `aliases`, sets it in `part`
// (reading its value with `value`) and returns true; throws std::invalid_argument with the key's
// message for a bad value.
template <typename Part>
bool ParseKeyFlag(const std::vector<typename settings::KeysOf<Part>::Key>& keys,
                  std::span<const FlagAlias> aliases, const std::string& flag,
                  const std::function<std::string()>& value, Part& part) {
  auto apply = [&](const typename settings::KeysOf<Part>::Key& k, const std::string& text) {
    if (Status s = k.set(part, text); !s.ok()) throw std::invalid_argument(s.message());
    return true;
  };
  for (const FlagAlias& alias : aliases) {
    if (flag == alias.flag) {
      if (const auto* k = settings::FindKey(keys, alias.key)) {
        return apply(*k, alias.fixed_value ? alias.fixed_value : value());
      }
    }
  }
  if (flag.rfind("--", 0) != 0) return false;
  std::string key = flag.substr(2);
  for (char& c : key) c = c == '-' ? '_' : c;
  const auto* k = settings::FindKey(keys, key);
  return k != nullptr && apply(*k, value());
}

// Usage lines for `keys`, as flags, each with its help, what it accepts and `defaults`' value.
template <typename Part>
std::string KeyFlagsUsage(const std::vector<typename settings::KeysOf<Part>::Key>& keys,
                          const Part& defaults) {
  std::string out;
  for (const auto& k : keys) {
    out += "  --" + settings::FlagOf(k.key) + " VALUE\n      " + k.help + "; " + k.values +
           " (default " + k.get(defaults) + ")\n";
  }
  return out;
}

// "a,b,c" -> {a, b, c} (empty items dropped).
std::vector<std::string> SplitList(const std::string& s);

// Usage lines for the encoder flags: every key of EncoderKeys() (encoder_keys.h) as the flag
// orthonetd takes for it (cnn_input: --cnn-input), with its help and the tools' default.
std::string EncoderFlagsUsage();

}  // namespace orthonet
