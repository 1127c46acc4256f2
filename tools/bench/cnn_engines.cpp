// orthonet-cnn-engines: the daemon's CNN engines (cnn_engine) side by side in one run (issue 44):
// OpenCV DNN float32 against libtorch float32 and bfloat16 on the same rendered views, each with
// its ModelNet10 full-split accuracy (1-NN, chi2, the three views' features concatenated, the
// object's own frame), the test answers that differ from OpenCV's, and its forward time.
#include <opencv2/core.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "eval_flags.h"
#include "manifest.h"
#include "orthonet/core/encoders/cnn_encoder.h"
#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/geometry/prepared_object.h"

namespace orthonet {
namespace {

constexpr const char* kUsage = R"(usage: orthonet-cnn-engines [options]

Runs every object of the manifest through the daemon's preparation (validation, the default
cleanup, the object's frame) and rendering, then through each CNN engine in turn on the same
input, and prints each engine's 1-NN chi2 accuracy on the test split (train as the memory) and
the test answers that differ from OpenCV DNN's, and its time per object (3 views): as measured
in the interleaved run, and as the median and 90th percentile of 30 forwards of one object on
their own.

  --manifest FILE     default ../shared/datasets/modelnet10/manifest.csv
  --cnn-model FILE    default ../shared/models/mobilenetv2-12-int8-dequant-f32.onnx
  --per-class N       at most N train and N test objects per category (default 0: all)
)";

using Clock = std::chrono::steady_clock;
double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

struct Engine {
  std::string name;
  std::unique_ptr<CnnEncoder> cnn;
  double interleaved_ms = 0;

  // The three views' features, as the daemon's encoder computes them.
  std::vector<float> Features(const std::vector<cv::Mat>& views) const {
    StatusOr<cv::Mat> out = cnn->Forward(views, cnn->options().feature_output);
    if (!out.ok()) throw std::runtime_error(out.status().message());
    return std::vector<float>(out->ptr<float>(), out->ptr<float>() + out->total());
  }
};

double Chi2(const std::vector<float>& a, const std::vector<float>& b) {
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double s = static_cast<double>(a[i]) + b[i];
    if (s > 0) d += (a[i] - b[i]) * static_cast<double>(a[i] - b[i]) / s;
  }
  return d;
}

int Run(int argc, char** argv) {
  std::string manifest = "../shared/datasets/modelnet10/manifest.csv";
  std::string model = "../shared/models/mobilenetv2-12-int8-dequant-f32.onnx";
  std::size_t per_class = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return 0;
    }
    if (i + 1 >= argc) {
      std::cerr << a << " needs a value\n\n" << kUsage;
      return 2;
    }
    if (a == "--manifest") {
      manifest = argv[++i];
    } else if (a == "--cnn-model") {
      model = argv[++i];
    } else if (a == "--per-class") {
      try {
        per_class = FlagNumber<std::size_t>(a, argv[++i]);
      } catch (const std::invalid_argument& e) {
        std::cerr << e.what() << "\n\n" << kUsage;
        return 2;
      }
    } else {
      std::cerr << "unknown option '" << a << "'\n\n" << kUsage;
      return 2;
    }
  }
  StatusOr<std::vector<ManifestEntry>> entries = ReadManifest(manifest);
  if (!entries.ok()) {
    std::cerr << entries.status().message() << "\n";
    return 1;
  }
  std::vector<Engine> engines;
  for (const auto& [engine, name] : std::vector<std::pair<CnnEngine, std::string>>{
           {CnnEngine::kOpenCv, "OpenCV DNN float32"},
           {CnnEngine::kTorch, "libtorch float32"},
           {CnnEngine::kTorchBf16, "libtorch bfloat16"}}) {
    CnnOptions options;
    options.model_path = model;
    options.engine = engine;
    StatusOr<std::unique_ptr<CnnEncoder>> cnn = CnnEncoder::Load(options);
    if (!cnn.ok()) {
      std::cerr << "cnn_engine " << CnnEngineName(engine) << ": " << cnn.status().message() << "\n";
      return 1;
    }
    engines.push_back({name + " (cnn_engine " + CnnEngineName(engine) + ")", std::move(*cnn)});
  }
  const CnnEncoder& renderer = *engines.front().cnn;

  struct Object {
    std::string category;
    bool test;
    std::vector<std::vector<float>> features;  // per engine
  };
  std::vector<Object> objects;
  std::map<std::string, std::size_t> taken;
  std::vector<cv::Mat> first_views;
  for (const ManifestEntry& e : *entries) {
    if (per_class > 0 && taken[e.category + e.split]++ >= per_class) continue;
    StatusOr<PointCloud> cloud = LoadPcdFile(e.path);
    if (!cloud.ok()) continue;
    StatusOr<PreparedObject> prepared =
        PrepareObject(std::move(cloud).value(), ValidationLimits{}, SensorCleanupDefaults());
    if (!prepared.ok()) continue;
    const std::array<cv::Mat, 3> rendered = renderer.Render(*prepared);
    const std::vector<cv::Mat> views(rendered.begin(), rendered.end());
    Object o{e.category, e.split == "test", {}};
    for (Engine& engine : engines) {
      const Clock::time_point t = Clock::now();
      o.features.push_back(engine.Features(views));
      engine.interleaved_ms += Ms(Clock::now() - t);
    }
    if (first_views.empty()) first_views = views;
    objects.push_back(std::move(o));
  }
  if (objects.empty()) {
    std::cerr << "no object of " << manifest << " could be read\n";
    return 1;
  }
  std::printf("%zu objects of %s, model %s\n\n", objects.size(), manifest.c_str(), model.c_str());
  std::printf(
      "| engine | test accuracy | class mean | answers unlike OpenCV's | ms per object, "
      "interleaved "
      "| ms per object, alone: median, p90 of 30 |\n");
  std::printf("| --- | --- | --- | --- | --- | --- |\n");
  std::vector<const Object*> opencv_answers;  // engine 0's nearest train object per test object
  for (std::size_t k = 0; k < engines.size(); ++k) {
    std::map<std::string, std::pair<int, int>> per;  // right, asked
    int right = 0, asked = 0, unlike = 0;
    for (const Object& q : objects) {
      if (!q.test) continue;
      double best = 1e300;
      const Object* winner = nullptr;
      for (const Object& r : objects) {
        if (r.test) continue;
        const double d = Chi2(q.features[k], r.features[k]);
        if (d < best) {
          best = d;
          winner = &r;
        }
      }
      const bool ok = winner && winner->category == q.category;
      if (k == 0) opencv_answers.push_back(winner);
      unlike += winner != opencv_answers[static_cast<std::size_t>(asked)];
      right += ok;
      ++asked;
      per[q.category].first += ok;
      ++per[q.category].second;
    }
    double class_mean = 0;
    for (const auto& [c, rc] : per) class_mean += static_cast<double>(rc.first) / rc.second;
    class_mean /= static_cast<double>(std::max<std::size_t>(per.size(), 1));
    std::vector<double> alone;
    for (int i = 0; i < 33; ++i) {
      const Clock::time_point t = Clock::now();
      (void)engines[k].Features(first_views);
      if (i >= 3) alone.push_back(Ms(Clock::now() - t));
    }
    std::sort(alone.begin(), alone.end());
    std::printf("| %s | %.4f (%d/%d) | %.4f | %d | %.2f | %.2f, %.2f |\n", engines[k].name.c_str(),
                asked ? static_cast<double>(right) / asked : 0.0, right, asked, class_mean, unlike,
                engines[k].interleaved_ms / static_cast<double>(objects.size()), alone[15],
                alone[27]);
  }
  return 0;
}

}  // namespace
}  // namespace orthonet

int main(int argc, char** argv) {
  try {
    return orthonet::Run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "orthonet-cnn-engines: " << e.what() << "\n";
    return 1;
  }
}
