// orthonet-eval: measures descriptors on labelled datasets (offline 1-NN / k-NN protocol).
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "manifest.h"
#include "offline_evaluation.h"
#include "orthonet/core/encoder_factory.h"
#include "orthonet/core/pcd_decoder.h"
#include "orthonet/core/prepared_object.h"

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

namespace {

constexpr const char* kUsage = R"(orthonet-eval: evaluate object descriptors on a labelled dataset

usage: orthonet-eval offline --manifest FILE [options]

Offline protocol (paper V-A): every 'train' row of the manifest is stored as one view of its
category; every 'test' row is classified by its nearest stored view (k = 1) or by a majority vote
of its k nearest views (ties: smaller summed distance). Prints instance accuracy
AIA = correct / test, class accuracy ACA = mean of the per-category accuracies, per-category
accuracy, the confusion matrix (rows: true, columns: predicted), nearest-view distance percentiles
and the mean time per object of each stage. Lists (a,b,c) evaluate every combination on the same
features: the objects are encoded once.

options:
  --manifest FILE        CSV with columns path, category, split
  --encoder NAME         good (default) or cnn
  --pooling LIST         cnn view pooling: max, avg, concat (default concat)
  --normalize LIST       descriptor normalisation before the distance: none, l1, l2, sqrt (default none)
  --distance LIST        chi2, js, l2, cosine (default chi2)
  --k LIST               neighbours that vote (default 1)
  --limit-per-class N    at most N train and N test objects per category (default all)
  --threads N            loading threads for weight-free encoders (default 2)
  --json                 print the result as JSON
  --quiet                no progress on stderr
 GOOD:
  --good-bins N          bins per side (default 5)
  --good-sign-rule R     per-axis (default) or author
  --good-threshold T     sign threshold, cloud units (default 0.0015)
  --good-margin M        grid margin, cloud units (default 0.02)
 CNN:
  --model FILE           ONNX backbone (default ../shared/models/mobilenetv2-12-int8-dequant-f32.onnx)
  --feature-output NAME  pooled-feature output (default feature); --feature-dim N (default 1280)
  --resolution PX        projection image side = network input (default 150)
  --image KIND           density (default), depth or occupancy
  --splat R              point disc radius, fraction of the image side (default 0.03)
  --no-invert            black background instead of white
  --cnn-threads N        OpenCV threads (default: OpenCV's choice)
  --frame-signs RULE     object frame's axis signs: pearson-per-axis (default), paper-product, solver
  --augment-signs        store each train object under all four sign choices of its frame
  --cache FILE           keep the encoded features in FILE.train/FILE.test and reuse them when
                         the encoder fingerprint and the objects match (grids without a new
                         CNN pass)
  --dump-views DIR       also write the three view images of the first test object of each
                         category to DIR as PNG (what the CNN sees)
)";

int Usage(const std::string& e) {
  std::cerr << "orthonet-eval: " << e << "\n\n" << kUsage;
  return 2;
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

}  // namespace

int main(int argc, char** argv) {
  using namespace orthonet;
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::cout << kUsage;
    return argc < 2 ? 2 : 0;
  }
  if (std::string(argv[1]) != "offline")
    return Usage("unknown mode '" + std::string(argv[1]) + "'");
  std::string manifest_path;
  EncoderSettings settings;
  settings.cnn.model_path = "../shared/models/mobilenetv2-12-int8-dequant-f32.onnx";
  OfflineOptions options;
  bool json = false;
  std::string dump_dir;
  try {
    for (int i = 2; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      auto check = [](const Status& s) {
        if (!s.ok()) throw std::invalid_argument(s.message());
      };
      if (a == "--manifest")
        manifest_path = value();
      else if (a == "--encoder")
        settings.kind = value();
      else if (a == "--good-bins")
        settings.good.bins = std::stoi(value());
      else if (a == "--good-threshold")
        settings.good.sign_threshold = std::stof(value());
      else if (a == "--good-margin")
        settings.good.margin = std::stof(value());
      else if (a == "--good-sign-rule") {
        StatusOr<GoodSignRule> r = ParseGoodSignRule(value());
        check(r.status());
        settings.good.sign_rule = *r;
      } else if (a == "--model")
        settings.cnn.model_path = value();
      else if (a == "--feature-output")
        settings.cnn.feature_output = value();
      else if (a == "--feature-dim")
        settings.cnn.feature_dim = std::stoul(value());
      else if (a == "--resolution")
        settings.cnn.render.resolution = std::stoi(value());
      else if (a == "--image") {
        StatusOr<ImageKind> k = ParseImageKind(value());
        check(k.status());
        settings.cnn.render.kind = *k;
      } else if (a == "--splat")
        settings.cnn.render.splat_radius = std::stof(value());
      else if (a == "--no-invert")
        settings.cnn.render.invert = false;
      else if (a == "--cnn-threads")
        settings.cnn.threads = std::stoi(value());
      else if (a == "--dump-views")
        dump_dir = value();
      else if (a == "--cache")
        options.cache_path = value();
      else if (a == "--augment-signs")
        options.augment_signs = true;
      else if (a == "--frame-signs") {
        StatusOr<AxisSignRule> r = ParseAxisSignRule(value());
        check(r.status());
        options.sign_rule = *r;
      } else if (a == "--pooling") {
        options.poolings.clear();
        for (const auto& p : SplitList(value())) {
          StatusOr<Pooling> x = ParsePooling(p);
          check(x.status());
          options.poolings.push_back(*x);
        }
      } else if (a == "--normalize") {
        options.normalizations.clear();
        for (const auto& p : SplitList(value())) {
          StatusOr<Normalization> x = ParseNormalization(p);
          check(x.status());
          options.normalizations.push_back(*x);
        }
      } else if (a == "--distance") {
        options.distances.clear();
        for (const auto& p : SplitList(value())) {
          auto d = ParseDistance(p);
          if (!d) throw std::invalid_argument("unknown distance " + p);
          options.distances.push_back(*d);
        }
      } else if (a == "--k") {
        options.ks.clear();
        for (const auto& p : SplitList(value())) options.ks.push_back(std::stoul(p));
      } else if (a == "--limit-per-class")
        options.limit_per_class = std::stoul(value());
      else if (a == "--threads")
        options.threads = static_cast<unsigned>(std::stoul(value()));
      else if (a == "--json")
        json = true;
      else if (a == "--quiet")
        options.progress = false;
      else if (a == "--help" || a == "-h") {
        std::cout << kUsage;
        return 0;
      } else
        throw std::invalid_argument("unknown option " + a);
    }
  } catch (const std::exception& e) {
    return Usage(e.what());
  }
  if (manifest_path.empty()) return Usage("--manifest is required");
  if (options.poolings.empty() || options.distances.empty() || options.ks.empty() ||
      options.normalizations.empty()) {
    return Usage("empty list");
  }
  // The encoder computes the view features once; pooling is applied by the evaluation.
  settings.cnn.pooling = options.poolings.front();
  StatusOr<std::vector<ManifestEntry>> manifest = ReadManifest(manifest_path);
  if (!manifest.ok()) {
    std::cerr << "orthonet-eval: " << manifest.status().message() << "\n";
    return 1;
  }
  StatusOr<std::unique_ptr<Encoder>> encoder = MakeEncoder(settings);
  if (!encoder.ok()) {
    std::cerr << "orthonet-eval: " << encoder.status().message() << "\n";
    return 1;
  }
  if (!dump_dir.empty()) {
    const auto* cnn = dynamic_cast<const CnnEncoder*>(encoder->get());
    if (!cnn) return Usage("--dump-views needs --encoder cnn");
    std::filesystem::create_directories(dump_dir);
    for (const ManifestEntry& e : SelectEntries(*manifest, "test", 1)) {
      StatusOr<PointCloud> cloud = LoadPcdFile(e.path);
      if (!cloud.ok()) continue;
      StatusOr<PreparedObject> object = PrepareObject(std::move(cloud).value(), ValidationLimits{});
      if (!object.ok()) continue;
      const auto views = cnn->Render(*object);
      for (ViewPlane v : kAllViews) {
        cv::imwrite(dump_dir + "/" + e.category + "_" + ViewPlaneName(v) + ".png",
                    views[static_cast<int>(v)]);
      }
    }
  }
  StatusOr<OfflineResult> r = RunOffline(*manifest, **encoder, options);
  if (!r.ok()) {
    std::cerr << "orthonet-eval: " << r.status().message() << "\n";
    return 1;
  }
  const StageTimes& t = r->times;
  if (json) {
    nlohmann::json j;
    j["encoder"] = r->encoder;
    j["train"] = r->train;
    j["test"] = r->test;
    j["skipped"] = r->skipped;
    j["categories"] = r->categories;
    j["ms_per_object"] = {{"load", t.load},    {"frame", t.frame}, {"render", t.render},
                          {"cnn", t.cnn},      {"pool", t.pool},   {"encode", t.encode},
                          {"search", t.search}};
    for (const ConfigResult& c : r->configs) {
      j["results"].push_back(
          {{"pooling", c.pooling},
           {"normalize", c.normalization},
           {"distance", c.distance},
           {"k", c.k},
           {"aia", c.aia},
           {"aca", c.aca},
           {"correct", c.correct},
           {"test", c.test},
           {"per_class", c.per_class},
           {"confusion", c.confusion},
           {"search_ms", c.search_ms},
           {"nearest_distance",
            {{"p50", c.nn_p50}, {"p95", c.nn_p95}, {"p99", c.nn_p99}, {"max", c.nn_max}}}});
    }
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << std::fixed << std::setprecision(4) << "encoder   " << r->encoder << "\nmemory    "
            << r->train << " train views\nqueries   " << r->test << " test objects (" << r->skipped
            << " objects skipped)\n\n";
  std::cout << "pooling  normalize  distance  k    AIA     ACA     search ms\n";
  for (const ConfigResult& c : r->configs) {
    std::cout << std::left << std::setw(9) << c.pooling << std::setw(11) << c.normalization
              << std::setw(10) << c.distance << std::setw(3) << c.k << "  " << c.aia << "  "
              << c.aca << "  " << std::setprecision(2) << c.search_ms << std::setprecision(4)
              << "\n";
  }
  const ConfigResult& c = r->configs.front();
  std::cout << "\nfirst configuration (" << c.pooling << ", " << c.normalization << ", "
            << c.distance << ", k=" << c.k << "): AIA " << c.aia << " (" << c.correct << "/"
            << c.test << "), ACA " << c.aca << "\nper category:\n";
  for (const auto& [cat, acc] : c.per_class) {
    std::cout << "  " << std::left << std::setw(14) << cat << acc << "\n";
  }
  std::cout << "confusion (rows true, columns predicted):\n" << std::setw(14) << "";
  for (const auto& cat : r->categories) std::cout << std::right << std::setw(7) << cat.substr(0, 6);
  std::cout << "\n";
  for (std::size_t i = 0; i < r->categories.size(); ++i) {
    std::cout << "  " << std::left << std::setw(12) << r->categories[i];
    for (int v : c.confusion[i]) std::cout << std::right << std::setw(7) << v;
    std::cout << "\n";
  }
  std::cout << "nearest-view distance of test objects: p50 " << c.nn_p50 << ", p95 " << c.nn_p95
            << ", p99 " << c.nn_p99 << ", max " << c.nn_max << "\n"
            << std::setprecision(3) << "ms per object: load " << t.load << ", frame " << t.frame;
  if (t.cnn > 0) {
    std::cout << ", render " << t.render << ", cnn " << t.cnn << ", pool " << t.pool;
  } else {
    std::cout << ", encode " << t.encode;
  }
  std::cout << ", search " << t.search << "\n";
  return 0;
}
