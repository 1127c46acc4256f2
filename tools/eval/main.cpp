// orthonet-eval: measures descriptors on labelled datasets (offline 1-NN protocol of the paper).
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "manifest.h"
#include "offline_evaluation.h"
#include "orthonet/core/encoder_factory.h"

namespace {

constexpr const char* kUsage = R"(orthonet-eval: evaluate object descriptors on a labelled dataset

usage: orthonet-eval offline --manifest FILE [options]

Offline protocol (paper V-A): every 'train' row of the manifest is stored as one view of its
category; every 'test' row is classified by its nearest stored view (1-NN). Prints instance
accuracy AIA = correct/test, class accuracy ACA = mean of per-category accuracies, per-category
accuracy, the confusion matrix (rows: true, columns: predicted) and mean time per object per stage.

options:
  --manifest FILE         CSV with columns path, category, split (e.g. ../shared/datasets/modelnet10/manifest.csv)
  --encoder NAME          good (default good)
  --good-bins N           GOOD bins per side (default 5)
  --good-sign-rule R      per-axis (default) or author
  --good-threshold T      GOOD sign threshold, cloud units (default 0.0015)
  --good-margin M         GOOD grid margin, cloud units (default 0.02)
  --distance D            chi2 (default) or l2
  --limit-per-class N     use at most N train and N test objects per category (default all)
  --threads N             encoding threads (default 2)
  --json                  print the result as JSON
  --quiet                 no progress on stderr
)";

int Usage(const std::string& e) {
  std::cerr << "orthonet-eval: " << e << "\n\n" << kUsage;
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace orthonet;
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::cout << kUsage;
    return argc < 2 ? 2 : 0;
  }
  if (std::string(argv[1]) != "offline") return Usage("unknown mode '" + std::string(argv[1]) + "'");
  std::string manifest_path;
  EncoderSettings settings;
  OfflineOptions options;
  bool json = false;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "orthonet-eval: " << a << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--manifest") manifest_path = value();
    else if (a == "--encoder") settings.kind = value();
    else if (a == "--good-bins") settings.good.bins = std::atoi(value().c_str());
    else if (a == "--good-threshold") settings.good.sign_threshold = std::stof(value());
    else if (a == "--good-margin") settings.good.margin = std::stof(value());
    else if (a == "--good-sign-rule") {
      StatusOr<GoodSignRule> r = ParseGoodSignRule(value());
      if (!r.ok()) return Usage(r.status().message());
      settings.good.sign_rule = *r;
    } else if (a == "--distance") {
      auto d = ParseDistance(value());
      if (!d) return Usage("unknown distance");
      options.distance = *d;
    } else if (a == "--limit-per-class") options.limit_per_class = std::stoul(value());
    else if (a == "--threads") options.threads = static_cast<unsigned>(std::stoul(value()));
    else if (a == "--json") json = true;
    else if (a == "--quiet") options.progress = false;
    else if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return 0;
    } else return Usage("unknown option " + a);
  }
  if (manifest_path.empty()) return Usage("--manifest is required");
  StatusOr<std::vector<ManifestEntry>> manifest = ReadManifest(manifest_path);
  if (!manifest.ok()) {
    std::cerr << "orthonet-eval: " << manifest.status().message() << "\n";
    return 1;
  }
  StatusOr<std::unique_ptr<Encoder>> encoder = MakeEncoder(settings);
  if (!encoder.ok()) return Usage(encoder.status().message());
  StatusOr<OfflineResult> r = RunOffline(*manifest, **encoder, options);
  if (!r.ok()) {
    std::cerr << "orthonet-eval: " << r.status().message() << "\n";
    return 1;
  }
  if (json) {
    nlohmann::json j;
    j["encoder"] = (*encoder)->fingerprint();
    j["distance"] = DistanceName(options.distance);
    j["train"] = r->train;
    j["test"] = r->test;
    j["skipped"] = r->skipped;
    j["aia"] = r->aia;
    j["aca"] = r->aca;
    j["per_class"] = r->per_class;
    j["categories"] = r->categories;
    j["confusion"] = r->confusion;
    j["nearest_distance"] = {{"p50", r->nn_p50}, {"p95", r->nn_p95}, {"p99", r->nn_p99},
                             {"max", r->nn_max}};
    j["ms_per_object"] = {{"load", r->times.load_ms},
                          {"prepare", r->times.prepare_ms},
                          {"encode", r->times.encode_ms},
                          {"search", r->times.search_ms}};
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << std::fixed << std::setprecision(4);
  std::cout << "encoder   " << (*encoder)->fingerprint() << "\ndistance  "
            << DistanceName(options.distance) << "\nmemory    " << r->train
            << " train views\nqueries   " << r->test << " test objects (" << r->skipped
            << " skipped)\nAIA       " << r->aia << "  (" << r->correct << "/" << r->test
            << ")\nACA       " << r->aca << "\n\nper category:\n";
  for (const auto& [c, acc] : r->per_class) std::cout << "  " << std::left << std::setw(14) << c << acc << "\n";
  std::cout << "\nconfusion (rows true, columns predicted):\n" << std::setw(14) << "";
  for (const auto& c : r->categories) std::cout << std::right << std::setw(7) << c.substr(0, 6);
  std::cout << "\n";
  for (std::size_t t = 0; t < r->categories.size(); ++t) {
    std::cout << "  " << std::left << std::setw(12) << r->categories[t];
    for (int v : r->confusion[t]) std::cout << std::right << std::setw(7) << v;
    std::cout << "\n";
  }
  std::cout << "\nnearest-view distance of test objects: p50 " << r->nn_p50 << ", p95 "
            << r->nn_p95 << ", p99 " << r->nn_p99 << ", max " << r->nn_max << "\n";
  std::cout << std::setprecision(3) << "\nms per object: load " << r->times.load_ms << ", frame "
            << r->times.prepare_ms << ", encode " << r->times.encode_ms << ", search "
            << r->times.search_ms << "\n";
  return 0;
}
