#include "eval_flags.h"

#include <sstream>
#include <stdexcept>

namespace orthonet {

const char* const kEncoderFlagsUsage = R"( GOOD:
  --good-bins N          bins per side (default 5)
  --good-sign-rule R     per-axis (default) or author
  --good-threshold T     sign threshold, cloud units (default 0.0015)
  --good-margin M        grid margin, cloud units (default 0.02)
 CNN:
  --model FILE           ONNX backbone (default ../shared/models/mobilenetv2-12-int8-dequant-f32.onnx)
  --feature-output NAME  pooled-feature output (default feature); --feature-dim N (default 1280)
  --map-pooling P        an output that is a spatial map [N,C,h,w] becomes C values by avg
                         (default), max or gemP (generalised mean, e.g. gem3), or stays whole
                         with none (then --feature-dim is C*h*w)
  --resolution PX        projection image side = network input (default 150)
  --image KIND           density (default), depth, occupancy, composite or shaded
  --normal-neighbours K  shaded images: points whose spread gives each normal (default 64)
  --splat R              point disc radius, fraction of the image side (default 0.03)
  --no-invert            black background instead of white
  --margin F             blank border on each side of the object, fraction of the image side
                         (default 0.24)
  --stretch-depth        depth images: visible depth range of each view spread over the grey range
  --cnn-threads N        OpenCV threads (default: OpenCV's choice)
)";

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
  if (a == "--good-bins") {
    settings.good.bins = std::stoi(value());
  } else if (a == "--good-threshold") {
    settings.good.sign_threshold = std::stof(value());
  } else if (a == "--good-margin") {
    settings.good.margin = std::stof(value());
  } else if (a == "--good-sign-rule") {
    StatusOr<GoodSignRule> r = ParseGoodSignRule(value());
    check(r.status());
    settings.good.sign_rule = *r;
  } else if (a == "--model") {
    settings.cnn.model_path = value();
  } else if (a == "--feature-output") {
    settings.cnn.feature_output = value();
  } else if (a == "--feature-dim") {
    settings.cnn.feature_dim = std::stoul(value());
  } else if (a == "--map-pooling") {
    StatusOr<MapPooling> p = ParseMapPooling(value(), settings.cnn.gem_power);
    check(p.status());
    settings.cnn.map_pooling = *p;
  } else if (a == "--resolution") {
    settings.cnn.render.resolution = std::stoi(value());
  } else if (a == "--image") {
    StatusOr<ImageKind> k = ParseImageKind(value());
    check(k.status());
    settings.cnn.render.kind = *k;
  } else if (a == "--normal-neighbours") {
    settings.cnn.render.normal_neighbours = std::stoi(value());
    check(CheckNormalNeighbours(settings.cnn.render.normal_neighbours, "--normal-neighbours"));
  } else if (a == "--splat") {
    settings.cnn.render.splat_radius = std::stof(value());
  } else if (a == "--stretch-depth") {
    settings.cnn.render.stretch_depth = true;
  } else if (a == "--margin") {
    settings.cnn.render.margin = std::stof(value());
  } else if (a == "--no-invert") {
    settings.cnn.render.invert = false;
  } else if (a == "--cnn-threads") {
    settings.cnn.threads = std::stoi(value());
  } else {
    return false;
  }
  return true;
}

}  // namespace orthonet
