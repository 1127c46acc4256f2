#include "eval_flags.h"

#include <sstream>
#include <stdexcept>

#include "orthonet/core/encoders/encoder_keys.h"

namespace orthonet {

namespace {

// The tools' older names of encoder keys, still accepted (the commands in docs/results use them):
// --resolution is cnn_input, --no-invert is cnn_invert false.
struct OldFlag {
  const char* flag;
  const char* key;
  const char* fixed_value;  // nullptr: the flag takes a value
};
constexpr OldFlag kOldFlags[] = {
    {"--feature-output", "cnn_feature_output", nullptr},
    {"--feature-dim", "cnn_feature_dim", nullptr},
    {"--resolution", "cnn_input", nullptr},
    {"--image", "cnn_image", nullptr},
    {"--normal-neighbours", "cnn_normal_neighbours", nullptr},
    {"--splat", "cnn_splat", nullptr},
    {"--margin", "cnn_margin", nullptr},
    {"--no-invert", "cnn_invert", "false"},
};

// A key as a flag: "--" and '-' for '_', as orthonetd's --help spells its flags.
std::string FlagOf(const std::string& key) {
  std::string flag = "--" + key;
  for (char& c : flag) c = c == '_' ? '-' : c;
  return flag;
}

const EncoderKey* FindEncoderKey(const std::string& key) {
  for (const EncoderKey& k : EncoderKeys()) {
    if (key == k.key) return &k;
  }
  return nullptr;
}

}  // namespace

std::string EncoderFlagsUsage() {
  const EncoderSettings defaults = DefaultToolEncoderSettings();
  std::ostringstream out;
  out << " The encoder (the keys of orthonetd's configuration, docs/configuration.md):\n";
  out << "  --cnn-model FILE       ONNX backbone (default " << defaults.cnn.model_path << ")\n";
  for (const EncoderKey& k : EncoderKeys()) {
    out << "  " << FlagOf(k.key) << " VALUE\n      " << k.help << "; " << k.values << " (default "
        << k.get(defaults) << ")\n";
  }
  out << R"(  --map-pooling P        an output that is a spatial map [N,C,h,w] becomes C values by avg
                         (default), max or gemP (generalised mean, e.g. gem3), or stays whole
                         with none (then --cnn-feature-dim is C*h*w)
  --stretch-depth        depth images: visible depth range of each view spread over the grey range
 Older names, still accepted: --model (--cnn-model), --feature-output, --feature-dim,
 --resolution (--cnn-input), --image, --normal-neighbours, --splat, --margin, --no-invert
 (--cnn-invert false).
)";
  return out.str();
}

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

std::optional<int> ParseFlags(int argc, char** argv, const FlagHandler& flag) {
  for (int i = 2; i < argc; ++i) {
    const std::string name = argv[i];
    const std::function<std::string()> value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(name + " needs a value");
      return argv[++i];
    };
    if (std::optional<int> code = flag(name, value)) return code;
  }
  return std::nullopt;
}

EncoderSettings DefaultToolEncoderSettings() {
  EncoderSettings settings;
  settings.cnn.model_path = "../shared/models/mobilenetv2-12-int8-dequant-f32.onnx";
  return settings;
}

bool ParseEncoderFlag(const std::string& a, const std::function<std::string()>& value,
                      EncoderSettings& settings) {
  auto check = [](const Status& s) {
    if (!s.ok()) throw std::invalid_argument(s.message());
  };
  if (a == "--cnn-model" || a == "--model") {
    settings.cnn.model_path = value();
    return true;
  }
  if (a == "--map-pooling") {
    StatusOr<MapPooling> p = ParseMapPooling(value(), settings.cnn.gem_power);
    check(p.status());
    settings.cnn.map_pooling = *p;
    return true;
  }
  if (a == "--stretch-depth") {
    settings.cnn.render.stretch_depth = true;
    return true;
  }
  for (const OldFlag& old : kOldFlags) {
    if (a == old.flag) {
      check(FindEncoderKey(old.key)->set(settings, old.fixed_value ? old.fixed_value : value()));
      return true;
    }
  }
  if (a.rfind("--", 0) != 0) return false;
  std::string key = a.substr(2);
  for (char& c : key) c = c == '-' ? '_' : c;
  const EncoderKey* k = FindEncoderKey(key);
  if (k == nullptr) return false;
  check(k->set(settings, value()));
  return true;
}

}  // namespace orthonet
