// orthonet-eval offline: the offline 1-NN / k-NN protocol on a labelled dataset.
#include <algorithm>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "eval_commands.h"
#include "eval_flags.h"
#include "manifest.h"
#include "offline_evaluation.h"
#include "orthonet/core/encoders/colour_cue_encoder.h"
#include "orthonet/core/encoders/encoder_factory.h"
#include "orthonet/core/geometry/cleanup_keys.h"
#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/geometry/prepared_object.h"
#include "orthonet/core/geometry/validation.h"

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

namespace orthonet {
namespace {

constexpr const char* kOfflineUsageHead = R"(usage: orthonet-eval offline --manifest FILE [options]

Offline protocol (paper V-A): every 'train' row of the manifest is stored as one view of its
category; every 'test' row is classified by its nearest stored view (k = 1), by a majority vote
of its k nearest views (ties: smaller summed distance) or by the local mean (the category whose
own k nearest views are nearest on average). Prints instance accuracy
AIA = correct / test, class accuracy ACA = mean of the per-category accuracies, per-category
accuracy, the confusion matrix (rows: true, columns: predicted), nearest-view distance percentiles
and the mean time per object of each stage. Lists (a,b,c) evaluate every combination on the same
features: the objects are encoded once.

options:
  --manifest FILE        CSV with columns path, category, split
  --encoder NAME         good (default), cnn or vfh
  --pooling LIST         cnn view pooling: max, avg, concat (default concat)
  --normalize LIST       descriptor normalisation before the distance: none, l1, l2, sqrt (default none)
  --distance LIST        chi2, js, l2, cosine (default chi2)
  --k LIST               neighbours that vote (default 1); with --augment-* k counts train
                         objects, each at its nearest stored frame
  --vote LIST            majority (default) or local-mean, as the daemon's vote_rule
  --leave-one-out        also score every configuration by leave-one-out on the train split and
                         name the one that scores best there: a choice that never sees test
  --precision P          train descriptors held as float32 (default) or float16 (queries
                         rounded alike), like the daemon's memory_precision (default float16)
  --limit-per-class N    at most N train and N test objects per category (default all)
  --threads N            loading threads for weight-free encoders (default 2)
  --json                 print the result as JSON
  --quiet                no progress on stderr
)";

constexpr const char* kOfflineUsageTail = R"( offline only:
  --frame-signs RULE     object frame's axis signs: pearson-per-axis (default), paper-product, solver
  --frame-up X,Y,Z       upright object frames with this up direction (ModelNet10: 0,0,1), as
                         orthonetd's frame_up (--up too); none (default): principal axes
  --augment-signs        store each train object under all four sign choices of its frame
                         (what orthonetd's stored_frames = all-signs, the CNN's default, does)
  --augment-mirror       and under the four of its mirror image (eight per object)
  --augment-swaps        and under the four with its first two axes swapped (eight per object;
                         not with --augment-mirror)
  --points N             thin every object with more than N points to N of them, spread evenly
                         over its point order (the shared clouds are in random order, so a
                         random subset): how accuracy depends on the cloud's density
  --cleanup              clean every object as orthonetd does by default (downsampling, main
                         clusters: core/object_cleanup.h) before its frame
  --cleanup-KEY VALUE    orthonetd's cleanup_* keys, with its checks: --cleanup-smoothing-radius R
                         also smooths every object before its frame (moving least squares within
                         R spacings; off by default there too), the others change --cleanup's
  --cache FILE           keep the encoded features in FILE.train/FILE.test and reuse them when
                         the encoder fingerprint and the objects match (grids without a new
                         CNN pass)
  --export-descriptors FILE
                         write the pooled train and test descriptors (first --pooling) to FILE
                         (input of orthonet_index_benchmark); with --augment-* one train row
                         per stored frame, as the memory holds them
  --dump-views DIR       also write the three view images of the first test object of each
                         category to DIR as PNG (what the CNN sees)

 trained classifier (paper V-B), beside the nearest neighbours, once per --pooling:
  --classifier mlp       train a network on the train descriptors and score test with it
  --mlp-hidden LIST      hidden layer widths (default 1024,512,256,128, the paper's); none: a
                         linear softmax
  --mlp-epochs N         default 200
  --mlp-lr X             first learning rate (default 0.01); it decays as lr / (1 + decay e / N)
  --mlp-decay X          default 10
  --mlp-dropout X        default 0.3, between the layers and before the softmax
  --mlp-batch N          default 32 (SGD with momentum 0.9)
  --mlp-frames F         own (default): each train object in its own frame; all: every stored
                         frame (with --augment-*) as a training row
  --mlp-query-frames F   own (default): score a query in its own frame; all: by the mean of the
                         network's probabilities over all its frames (with --augment-*: as many
                         as a train object has; one CNN pass each)
  --mlp-validation F     hold out every round(1/F)-th train object of each category, train on the
                         rest and score those instead of test (to choose settings)
  --seed N               the network's seed (default 1): the same seed gives the same result
)";

std::string OfflineUsageText() {
  return kOfflineUsageHead + EncoderFlagsUsage() + kOfflineUsageTail;
}

// A comma-separated list, each item through a StatusOr parser; a bad item throws its message.
template <typename T>
std::vector<T> ParseEach(const std::string& list, StatusOr<T> (*parse)(const std::string&)) {
  std::vector<T> out;
  for (const std::string& item : SplitList(list)) {
    StatusOr<T> x = parse(item);
    if (!x.ok()) throw std::invalid_argument(x.status().message());
    out.push_back(*x);
  }
  return out;
}

// The configuration with the best leave-one-out AIA (the first of equals); null if not run.
const ConfigResult* ChosenByLeaveOneOut(const OfflineResult& r) {
  const ConfigResult* best = nullptr;
  for (const ConfigResult& c : r.configs) {
    if (c.loo_aia >= 0 && (!best || c.loo_aia > best->loo_aia)) best = &c;
  }
  return best;
}

int OfflineUsage(const std::string& e) { return UsageError("offline", e, OfflineUsageText()); }

}  // namespace

int OfflineCommand(int argc, char** argv) {
  std::string manifest_path;
  EncoderSettings settings = DefaultToolEncoderSettings();
  OfflineOptions options;
  bool json = false;
  std::string dump_dir;
  bool classifier_wanted = false;
  ClassifierEvaluation mlp;
  // --cleanup starts from the daemon's cleanup and the --cleanup-* keys change it, in whichever
  // order they come: the keys are checked as they are read and applied once all are read.
  bool cleanup_defaults = false;
  std::vector<std::pair<std::string, std::string>> cleanup_flags;
  CleanupOptions checked_cleanup;  // where they are checked as they are read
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
      else if (ParseEncoderFlag(a, value, settings)) {
      } else if (a == "--dump-views")
        dump_dir = value();
      else if (a == "--cache")
        options.cache_path = value();
      else if (a == "--export-descriptors")
        options.export_path = value();
      else if (a == "--augment-signs")
        options.augment_signs = true;
      else if (a == "--augment-mirror")
        options.augment_signs = options.augment_mirror = true;
      else if (a == "--augment-swaps")
        options.augment_signs = options.augment_swaps = true;
      else if (a == "--frame-signs") {
        StatusOr<AxisSignRule> r = ParseAxisSignRule(value());
        check(r.status());
        options.sign_rule = *r;
      } else if (a == "--frame-up" || a == "--up") {
        StatusOr<std::optional<Eigen::Vector3d>> up = ParseUpDirection(value());
        check(up.status());
        options.up = *up;
      } else if (a == "--pooling") {
        options.poolings = ParseEach(value(), ParsePooling);
      } else if (a == "--normalize") {
        options.normalizations = ParseEach(value(), ParseNormalization);
      } else if (a == "--distance") {
        options.distances.clear();
        for (const auto& p : SplitList(value())) {
          auto d = ParseDistance(p);
          if (!d) throw std::invalid_argument("unknown distance " + p);
          options.distances.push_back(*d);
        }
      } else if (a == "--k") {
        options.ks.clear();
        for (const auto& p : SplitList(value()))
          options.ks.push_back(FlagNumber<std::size_t>(a, p));
      } else if (a == "--vote") {
        options.votes = ParseEach(value(), ParseVoteRule);
      } else if (a == "--leave-one-out") {
        options.leave_one_out = true;
      } else if (a == "--precision") {
        const std::string p = value();
        auto x = ParsePrecision(p);
        if (!x) throw std::invalid_argument("precision must be float32 or float16, not " + p);
        options.precision = *x;
      } else if (a == "--points") {
        const std::string v = value();
        const std::size_t least = ValidationLimits{}.min_points;
        // stoul would take "-5" (wrapped around) and "512abc"; only whole numbers (up to nine
        // digits, more than any cloud the daemon accepts) do.
        if (v.empty() || v.size() > 9 || v.find_first_not_of("0123456789") != std::string::npos ||
            (options.points_per_object = FlagNumber<std::size_t>(a, v)) < least) {
          throw std::invalid_argument("--points must be a whole number of at least " +
                                      std::to_string(least) + " (fewer are refused as an object)");
        }
      } else if (a == "--cleanup") {
        cleanup_defaults = true;
      } else if (std::string text; ParseKeyFlag(
                     CleanupKeys(), {}, a, [&] { return text = value(); }, checked_cleanup)) {
        cleanup_flags.emplace_back(a, text);
      } else if (a == "--limit-per-class")
        options.limit_per_class = FlagNumber<std::size_t>(a, value());
      else if (a == "--threads")
        options.threads = static_cast<unsigned>(FlagNumber<std::size_t>(a, value()));
      else if (a == "--json")
        json = true;
      else if (a == "--quiet")
        options.progress = false;
      else if (a == "--classifier") {
        const std::string v = value();
        if (v == "mlp") {
          classifier_wanted = true;
        } else if (v != "memory") {
          throw std::invalid_argument("--classifier must be memory or mlp, not " + v);
        }
      } else if (a == "--mlp-hidden") {
        const std::string v = value();
        mlp.network.hidden.clear();
        if (v != "none") {
          for (const auto& p : SplitList(v))
            mlp.network.hidden.push_back(FlagNumber<std::size_t>(a, p));
        }
      } else if (a == "--mlp-epochs")
        mlp.network.epochs = FlagNumber<std::size_t>(a, value());
      else if (a == "--mlp-lr")
        mlp.network.learning_rate = FlagNumber<float>(a, value());
      else if (a == "--mlp-decay")
        mlp.network.decay = FlagNumber<float>(a, value());
      else if (a == "--mlp-dropout")
        mlp.network.dropout = FlagNumber<float>(a, value());
      else if (a == "--mlp-batch")
        mlp.network.batch_size = FlagNumber<std::size_t>(a, value());
      else if (a == "--mlp-frames") {
        const std::string v = value();
        if (v != "own" && v != "all") throw std::invalid_argument("--mlp-frames is own or all");
        mlp.all_frames = v == "all";
      } else if (a == "--mlp-query-frames") {
        const std::string v = value();
        if (v != "own" && v != "all")
          throw std::invalid_argument("--mlp-query-frames is own or all");
        mlp.query_frames = v == "all";
      } else if (a == "--mlp-validation") {
        mlp.validation = FlagNumber<double>(a, value());
        if (!(mlp.validation > 0 && mlp.validation < 1)) {
          throw std::invalid_argument("--mlp-validation must be in (0, 1)");
        }
      } else if (a == "--seed")
        mlp.network.seed = FlagNumber<std::uint64_t>(a, value());
      else if (a == "--help" || a == "-h") {
        std::cout << OfflineUsageText();
        return 0;
      } else
        throw std::invalid_argument("unknown option " + a);
    }
    if (cleanup_defaults) options.cleanup = SensorCleanupDefaults();
    for (const auto& [flag, text] : cleanup_flags) {
      ParseKeyFlag(
          CleanupKeys(), {}, flag, [&text] { return text; }, options.cleanup);
    }
  } catch (const std::exception& e) {
    return OfflineUsage(e.what());
  }
  if (manifest_path.empty()) return OfflineUsage("--manifest is required");
  if (classifier_wanted) {
    mlp.network.threads = std::max(1u, options.threads);
    if (Status s = mlp.network.Validate(); !s.ok()) return OfflineUsage(s.message());
    options.classifier = mlp;
  }
  if (mlp.query_frames && (!options.augment_signs || settings.kind != "cnn")) {
    return OfflineUsage(
        "--mlp-query-frames all needs --encoder cnn and --augment-* (a query's other frames are "
        "its variants)");
  }
  if (options.augment_mirror && options.augment_swaps) {
    return OfflineUsage("--augment-mirror and --augment-swaps do not combine (eight views each)");
  }
  if (options.up && (options.augment_mirror || options.augment_swaps)) {
    // Their variants 4-7 turn Z over, which an upright frame never is.
    return OfflineUsage(
        "--up takes --augment-signs (its quarter turns), not --augment-mirror or swaps");
  }
  if (options.poolings.empty() || options.distances.empty() || options.ks.empty() ||
      options.normalizations.empty() || options.votes.empty()) {
    return OfflineUsage("empty list");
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
    const auto* cnn = dynamic_cast<const CnnEncoder*>(&ShapeEncoder(**encoder));
    if (!cnn) return OfflineUsage("--dump-views needs --encoder cnn");
    std::filesystem::create_directories(dump_dir);
    for (const ManifestEntry& e : SelectEntries(*manifest, "test", 1)) {
      StatusOr<PointCloud> cloud = LoadPcdFile(e.path);
      if (!cloud.ok()) continue;
      StatusOr<PreparedObject> object = PrepareObject(
          ThinCloud(std::move(cloud).value(), options.points_per_object), ValidationLimits{},
          options.cleanup, FrameOptions{options.sign_rule, options.up});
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
    if (options.points_per_object) j["points_per_object"] = options.points_per_object;
    j["test"] = r->test;
    j["skipped"] = r->skipped;
    j["categories"] = r->categories;
    j["precision"] = PrecisionName(options.precision);
    j["ms_per_object"] = {{"load", t.load},    {"frame", t.frame}, {"render", t.render},
                          {"cnn", t.cnn},      {"pool", t.pool},   {"encode", t.encode},
                          {"search", t.search}};
    for (const ConfigResult& c : r->configs) {
      j["results"].push_back(
          {{"pooling", c.pooling},
           {"normalize", c.normalization},
           {"distance", c.distance},
           {"vote", c.vote},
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
      if (c.loo_aia >= 0) {
        j["results"].back()["leave_one_out"] = {{"aia", c.loo_aia}, {"aca", c.loo_aca}};
      }
    }
    if (const ConfigResult* chosen = ChosenByLeaveOneOut(*r)) {
      j["chosen_by_leave_one_out"] = chosen - r->configs.data();
    }
    for (const auto& [pooling, c] : r->classifier_scores) {
      const ClassifierOptions& o = mlp.network;
      j["classifier"].push_back({{"pooling", pooling},
                                 {"scored_on", c.scored_on},
                                 {"aia", c.aia},
                                 {"aca", c.aca},
                                 {"correct", c.correct},
                                 {"scored", c.scored},
                                 {"per_class", c.per_class},
                                 {"confusion", c.confusion},
                                 {"training_rows", c.rows},
                                 {"train_seconds", c.train_seconds},
                                 {"predict_ms", c.predict_ms},
                                 {"final_loss", c.final_loss},
                                 {"final_train_accuracy", c.final_train_accuracy},
                                 {"hidden", o.hidden},
                                 {"epochs", o.epochs},
                                 {"learning_rate", o.learning_rate},
                                 {"decay", o.decay},
                                 {"dropout", o.dropout},
                                 {"batch", o.batch_size},
                                 {"momentum", o.momentum},
                                 {"seed", o.seed},
                                 {"threads", o.threads},
                                 {"frames", mlp.all_frames ? "all" : "own"},
                                 {"query_frames", mlp.query_frames ? "all" : "own"},
                                 {"validation", mlp.validation}});
    }
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << std::fixed << std::setprecision(4) << "encoder   " << r->encoder << "\nmemory    "
            << r->train << " train views\nqueries   " << r->test << " test objects (" << r->skipped
            << " objects skipped)\n";
  if (options.points_per_object) {
    std::cout << "points    objects thinned to at most " << options.points_per_object << "\n";
  }
  std::cout << "\n";
  const bool loo = options.leave_one_out;
  std::cout << "pooling  normalize  distance  vote        k    AIA     ACA     search ms"
            << (loo ? "  LOO AIA  LOO ACA" : "") << "\n";
  for (const ConfigResult& c : r->configs) {
    std::cout << std::left << std::setw(9) << c.pooling << std::setw(11) << c.normalization
              << std::setw(10) << c.distance << std::setw(12) << c.vote << std::setw(3) << c.k
              << "  " << c.aia << "  " << c.aca << "  " << std::setw(9) << std::setprecision(2)
              << c.search_ms << std::setprecision(4);
    if (loo) std::cout << "  " << c.loo_aia << "   " << c.loo_aca;
    std::cout << "\n";
  }
  if (const ConfigResult* chosen = ChosenByLeaveOneOut(*r)) {
    std::cout << "\nchosen by leave-one-out on train (" << chosen->pooling << ", "
              << chosen->normalization << ", " << chosen->distance << ", " << chosen->vote
              << ", k=" << chosen->k << "): LOO AIA " << chosen->loo_aia << ", test AIA "
              << chosen->aia << " (" << chosen->correct << "/" << chosen->test << "), ACA "
              << chosen->aca << "\n";
  }
  const ConfigResult& c = r->configs.front();
  std::cout << "\nfirst configuration (" << c.pooling << ", " << c.normalization << ", "
            << c.distance << ", " << c.vote << ", k=" << c.k << "): AIA " << c.aia << " ("
            << c.correct << "/" << c.test << "), ACA " << c.aca << "\nper category:\n";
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
  for (const auto& [pooling, s] : r->classifier_scores) {
    std::cout << "trained classifier, pooling " << pooling << ", scored on " << s.scored_on
              << ": AIA " << s.aia << " (" << s.correct << "/" << s.scored << "), ACA " << s.aca
              << std::setprecision(1) << "; trained on " << s.rows << " rows in " << s.train_seconds
              << " s" << std::setprecision(4) << "\n";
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

}  // namespace orthonet
