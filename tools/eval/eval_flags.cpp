#include "eval_flags.h"

#include <iostream>
#include <sstream>
#include <stdexcept>

#include "orthonet/core/encoders/encoder_keys.h"

namespace orthonet {

namespace {

// The tools' older names of encoder keys, still accepted (the commands in docs/results use them).
constexpr FlagAlias kOldEncoderFlags[] = {
    {"--feature-output", "cnn_feature_output"},
    {"--feature-dim", "cnn_feature_dim"},
    {"--resolution", "cnn_input"},
    {"--image", "cnn_image"},
    {"--normal-neighbours", "cnn_normal_neighbours"},
    {"--splat", "cnn_splat"},
    {"--margin", "cnn_margin"},
    {"--no-invert", "cnn_invert", "false"},
};

}  // namespace

std::string EncoderFlagsUsage() {
  const EncoderSettings defaults = DefaultToolEncoderSettings();
  std::ostringstream out;
  out << " The encoder (the keys of orthonetd's configuration, docs/configuration.md):\n";
  out << "  --cnn-model FILE       ONNX backbone (default " << defaults.cnn.model_path << ")\n";
  out << KeyFlagsUsage(EncoderKeys(), defaults);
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

int UsageError(const std::string& mode, const std::string& error, const std::string& usage) {
  std::cerr << "orthonet-eval " << mode << ": " << error << "\n\n" << usage;
  return 2;
}

std::optional<int> ParseFlags(int argc, char** argv, const FlagHandler& flag,
                              const std::function<int(const std::string&)>& usage) {
  try {
    for (int i = 2; i < argc; ++i) {
      const std::string name = argv[i];
      const std::function<std::string()> value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(name + " needs a value");
        return argv[++i];
      };
      if (std::optional<int> code = flag(name, value)) return code;
    }
  } catch (const std::invalid_argument& e) {
    return usage(e.what());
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
  return ParseKeyFlag(EncoderKeys(), kOldEncoderFlags, a, value, settings);
}

}  // namespace orthonet
