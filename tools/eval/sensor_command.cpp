// orthonet-eval sensor: recognition of what a robot's sensor sends (partial views, noise, stray
// points, few examples, objects never taught), measured with the daemon's own pipeline: every
// object goes through PrepareObject with the daemon's cleanup, is stored under the encoder's
// stored frames in an InstanceMemory held as float16 (orthonetd's memory_precision), and is
// classified with the encoder's vote rule and unknown decision, as orthonetd does.
#include <algorithm>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>
#include <string>

#include "auroc.h"
#include "eval_commands.h"
#include "eval_flags.h"
#include "manifest.h"
#include "orthonet/core/encoders/encoder_factory.h"
#include "orthonet/core/geometry/cleanup_keys.h"
#include "orthonet/core/geometry/object_cleanup.h"
#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/geometry/prepared_object.h"
#include "orthonet/core/geometry/stored_frames.h"
#include "orthonet/core/geometry/visible_points.h"
#include "orthonet/core/memory/instance_memory.h"
#include "orthonet/core/memory/open_set.h"
#include "orthonet/core/memory/open_set_keys.h"
#include "orthonet/core/status_macros.h"
#include "sensor_variants.h"

namespace orthonet {
namespace {

constexpr const char* kSensorUsageHead = R"(usage: orthonet-eval sensor --manifest FILE [options]

Recognition of sensor-like views through the daemon's pipeline (cleanup, stored frames, float16
memory, vote rule, unknown decision). Per seed, N train and M test objects of every category are
drawn; each row teaches the train objects (complete, or as the variant) and recognizes the test
objects as the row's variant. A refused test view counts as wrong (a robot got an error).
Rows:
  clean                    complete clouds both sides
  noise                    test with Gaussian noise, sigma 1% of the box diagonal
  partial                  test: what one camera sees from the upper hemisphere (hidden point
                           removal, Katz et al. 2007), taught complete
  partial-taught-partial   train and test partial (each its own random viewpoint)
  outliers                 test with 3% stray points, uniform in a box 3x the object's centred
                           1.5 box diagonals away
With --known K, K categories (drawn per seed) are taught and the test objects of all of them are
asked: the open-set figures (AUROC of the novelty score between known and new categories, the
share of new-category objects answered unknown, of known ones answered unknown).

options:
  --manifest FILE          CSV with columns path, category, split
  --encoder NAME           good (default), cnn or vfh
  --rows LIST              rows to run (default clean,noise,partial,partial-taught-partial,outliers)
  --train-per-class N      train objects per category (default 50)
  --test-per-class M       test objects per category (default 40)
  --seeds LIST             seeds of the draws and variants (default 1)
  --known K                open set: teach K categories, ask all (default 0: closed set)
  --no-cleanup             skip the daemon's cleanup (orthonetd cleanup_* = 0)
  --cleanup-KEY VALUE      cleanup settings other than the daemon's defaults: each of its
                           cleanup_* keys (--cleanup-max-points, --cleanup-outlier-neighbours,
                           --cleanup-outlier-stddev, --cleanup-cluster-tolerance,
                           --cleanup-cluster-keep-fraction, --cleanup-smoothing-radius), with the
                           same checks
  --frame-up X,Y,Z         upright object frames with this up direction (ModelNet10's is 0,0,1),
                           as orthonetd's frame_up (default none: principal axes; --up too)
  --validation             ask train objects not taught instead of test objects (choosing
                           settings without looking at test)
  --camera-views V         also store every train object as the V views a camera sees from
                           the upper hemisphere, as TeachRequest.camera_views (0 = only as
                           given; default 0)
  --neighbours K           override the encoder's neighbours
  --vote RULE              override the encoder's vote rule (majority, local-mean)
  --unknown-distance D     override the encoder's unknown distance (0: never unknown)
  --open-set MODE          calibrated (default: the daemon's, open_set.h) or distance (the
                           encoder's absolute unknown distance)
  --unknown-KEY VALUE      the calibration's settings, as orthonetd's unknown_* keys (below;
                           --open-set-quantile, --open-set-margin and --open-set-neighbours too)
  --json                   print the result as JSON
  --quiet                  no progress on stderr
)";

// Older names of the open set's keys, still taken.
constexpr FlagAlias kOpenSetAliases[] = {{"--open-set-quantile", "unknown_quantile"},
                                         {"--open-set-margin", "unknown_margin"},
                                         {"--open-set-neighbours", "unknown_neighbours"}};

std::string SensorUsageText() {
  return kSensorUsageHead + KeyFlagsUsage(OpenSetKeys(), OpenSetOptions{}) + EncoderFlagsUsage();
}

int SensorUsage(const std::string& e) { return UsageError("sensor", e, SensorUsageText()); }

std::string Num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

struct Row {
  std::string name;
  SensorVariant train, test;
};

StatusOr<Row> ParseRow(const std::string& name) {
  if (name == "clean") return Row{name, SensorVariant::kClean, SensorVariant::kClean};
  if (name == "noise") return Row{name, SensorVariant::kClean, SensorVariant::kNoise};
  if (name == "partial") return Row{name, SensorVariant::kClean, SensorVariant::kPartial};
  if (name == "partial-taught-partial") {
    return Row{name, SensorVariant::kPartial, SensorVariant::kPartial};
  }
  if (name == "outliers") return Row{name, SensorVariant::kClean, SensorVariant::kOutliers};
  return InvalidArgument("unknown row '" + name +
                         "' (clean, noise, partial, partial-taught-partial, outliers)");
}

struct SensorOptions {
  std::string manifest;
  EncoderSettings encoder = DefaultToolEncoderSettings();
  std::vector<Row> rows;
  std::size_t train_per_class = 50, test_per_class = 40, known = 0, camera_views = 0;
  std::vector<std::uint64_t> seeds = {1};
  bool cleanup = true, json = false, progress = true;
  // Test objects from the train split's rows not drawn for teaching: for choosing settings
  // without looking at test.
  bool validation = false;
  CleanupOptions cleanup_options = SensorCleanupDefaults();
  FrameOptions frame;  // orthonetd's frame_up
  std::optional<std::size_t> neighbours;
  std::optional<VoteRule> vote;
  std::optional<float> unknown_distance;
  // The daemon's open_set: calibrated on the memory (open_set.h), or the absolute distance.
  bool calibrated = true;
  OpenSetOptions open_set;
};

struct Draw {
  std::vector<std::string> known;  // categories taught
  std::vector<const ManifestEntry*> train, test;
};

// Per category (in manifest order), a seeded shuffle of its rows of each split.
Draw DrawSplit(const std::vector<ManifestEntry>& all, const SensorOptions& o, std::uint64_t seed) {
  std::map<std::string, std::vector<const ManifestEntry*>> train, test;
  std::vector<std::string> categories;
  for (const ManifestEntry& e : all) {
    if (!train.count(e.category) && !test.count(e.category)) categories.push_back(e.category);
    (e.split == "train" ? train : test)[e.category].push_back(&e);
  }
  std::mt19937_64 rng(seed);
  Draw d;
  d.known = categories;
  if (o.known > 0 && o.known < categories.size()) {
    std::shuffle(d.known.begin(), d.known.end(), rng);
    d.known.resize(o.known);
    std::sort(d.known.begin(), d.known.end());
  }
  const std::set<std::string> known(d.known.begin(), d.known.end());
  for (const std::string& c : categories) {
    auto tr = train[c], te = test[c];
    std::shuffle(tr.begin(), tr.end(), rng);
    std::shuffle(te.begin(), te.end(), rng);
    std::size_t taught = 0;
    if (known.count(c) || o.validation) {
      for (; taught < tr.size() && taught < o.train_per_class; ++taught) {
        if (known.count(c)) d.train.push_back(tr[taught]);
      }
    }
    if (o.validation) te.assign(tr.begin() + static_cast<std::ptrdiff_t>(taught), tr.end());
    for (std::size_t i = 0; i < te.size() && i < o.test_per_class; ++i) d.test.push_back(te[i]);
  }
  return d;
}

// One object's variant for one seed: the same (seed, path, variant) always gives the same cloud.
std::mt19937_64 VariantRng(std::uint64_t seed, const std::string& path, SensorVariant v,
                           std::size_t extra = 0) {
  std::seed_seq seq{seed, std::hash<std::string>{}(path), static_cast<std::uint64_t>(v),
                    static_cast<std::uint64_t>(extra)};
  return std::mt19937_64(seq);
}

class CloudCache {
 public:
  const PointCloud* Get(const std::string& path) {
    auto it = clouds_.find(path);
    if (it == clouds_.end()) {
      StatusOr<PointCloud> c = LoadPcdFile(path);
      it = clouds_.emplace(path, c.ok() ? std::move(c).value() : PointCloud{}).first;
    }
    return it->second.empty() ? nullptr : &it->second;
  }

 private:
  std::map<std::string, PointCloud> clouds_;
};

struct RowResult {
  std::string row;
  std::uint64_t seed = 0;
  std::size_t taught_views = 0, test = 0, correct = 0, refused = 0, unknown = 0;
  // Open set.
  std::size_t known_test = 0, known_correct = 0, known_unknown = 0, new_test = 0, new_unknown = 0;
  // Of the distance, the novelty and the ratio of the nearest to the runner-up's nearest view.
  double auroc = -1, auroc_novelty = -1, auroc_ratio = -1;
  float threshold = 0;  // the calibrated novelty threshold (0: none)
  // Points of the test views as sent and after cleanup (the frame's input).
  std::size_t points_sent = 0, points_kept = 0;
  double accuracy() const { return test ? static_cast<double>(correct) / test : 0; }
};

class Evaluation {
 public:
  Evaluation(const SensorOptions& o, const Encoder& encoder) : o_(o), encoder_(encoder) {
    cleanup_ = o.cleanup ? o.cleanup_options : CleanupOptions{};
    frames_ = encoder.default_stored_frames();
    rule_ = encoder.default_neighbour_rule();
    if (o.neighbours) rule_.neighbours = *o.neighbours;
    if (o.vote) rule_.vote = *o.vote;
    unknown_ = o.unknown_distance.value_or(encoder.default_unknown_distance());
  }

  StatusOr<RowResult> Run(const std::vector<ManifestEntry>& all, const Row& row,
                          std::uint64_t seed) {
    const Draw draw = DrawSplit(all, o_, seed);
    InstanceMemory memory(encoder_.dimension(), DistanceKind::kChiSquared,
                          SearchOptions{DescriptorPrecision::kFloat16}, FrameCount(frames_),
                          encoder_.cue_dimension());
    RowResult r;
    r.row = row.name;
    r.seed = seed;
    // Teach: every train object as the row's variant, plus its rendered partial views.
    std::vector<PreparedObject> objects;
    std::vector<std::string> labels;
    for (const ManifestEntry* e : draw.train) {
      const PointCloud* cloud = clouds_.Get(e->path);
      if (!cloud) continue;
      std::mt19937_64 rng = VariantRng(seed, e->path, row.train);
      StatusOr<PreparedObject> taught = PrepareObject(MakeVariant(*cloud, row.train, rng),
                                                      ValidationLimits{}, cleanup_, o_.frame);
      if (!taught.ok()) continue;
      // As the daemon's Teach: the camera views are cut out of the cleaned object.
      std::vector<PointCloud> cut;
      for (const auto& eye :
           HemisphereViewpoints(taught->cloud, o_.camera_views, 3.0, o_.frame.above())) {
        cut.push_back(VisiblePart(taught->cloud, eye));
      }
      objects.push_back(std::move(taught).value());
      labels.push_back(e->category);
      for (PointCloud& v : cut) {
        StatusOr<PreparedObject> p =
            PrepareObject(std::move(v), ValidationLimits{}, CutViewCleanup(cleanup_), o_.frame);
        if (!p.ok()) continue;
        objects.push_back(std::move(p).value());
        labels.push_back(e->category);
      }
    }
    std::uint64_t next_id = 1;
    for (std::size_t begin = 0; begin < objects.size(); begin += kChunk) {
      const std::size_t end = std::min(objects.size(), begin + kChunk);
      std::vector<const PreparedObject*> ptrs;
      for (std::size_t i = begin; i < end; ++i) ptrs.push_back(&objects[i]);
      ORTHONET_ASSIGN_OR_RETURN(std::vector<Descriptor> d,
                                EncodeForMemory(ptrs, frames_, encoder_));
      for (std::size_t i = begin; i < end; ++i) memory.Add(next_id++, labels[i], d[i - begin]);
      Progress("teach", end, objects.size());
    }
    r.taught_views = memory.num_views();
    OpenSetCalibration calibration(o_.open_set);
    calibration.Refresh(memory);
    r.threshold = calibration.threshold();
    // Recognize.
    const std::set<std::string> known(draw.known.begin(), draw.known.end());
    std::vector<double> known_scores, new_scores, known_novelty, new_novelty, known_ratio,
        new_ratio;
    std::vector<PreparedObject> queries;
    std::vector<const ManifestEntry*> asked;
    for (const ManifestEntry* e : draw.test) {
      const PointCloud* cloud = clouds_.Get(e->path);
      if (!cloud) continue;
      std::mt19937_64 rng = VariantRng(seed, e->path, row.test, 1);
      StatusOr<PreparedObject> p =
          PrepareObject(MakeVariant(*cloud, row.test, rng), ValidationLimits{}, cleanup_, o_.frame);
      const bool is_known = known.count(e->category) > 0;
      ++r.test;
      (is_known ? r.known_test : r.new_test)++;
      if (!p.ok()) {
        ++r.refused;
        continue;
      }
      r.points_sent += p->as_received().size();
      r.points_kept += p->cloud.size();
      queries.push_back(std::move(p).value());
      asked.push_back(e);
    }
    for (std::size_t begin = 0; begin < queries.size(); begin += kChunk) {
      const std::size_t end = std::min(queries.size(), begin + kChunk);
      std::vector<const PreparedObject*> ptrs;
      for (std::size_t i = begin; i < end; ++i) ptrs.push_back(&queries[i]);
      ORTHONET_ASSIGN_OR_RETURN(std::vector<Descriptor> d, encoder_.EncodeBatch(ptrs));
      for (std::size_t i = begin; i < end; ++i) {
        const Classification c =
            ClassifyOpenSet(memory, o_.calibrated ? &calibration : nullptr, d[i - begin], 3,
                            unknown_, rule_.neighbours, rule_.vote);
        // The winner's scores whether or not it was answered unknown: an unknown answer keeps
        // the winner first among its candidates, and its distance.
        const std::string winner = c.candidates.empty() ? "" : c.candidates.front().category;
        const float to_winner =
            o_.open_set.neighbours > 1
                ? memory.DistanceToCategory(d[i - begin], winner, o_.open_set.neighbours)
                : c.distance;
        const double novelty = calibration.Novelty(winner, to_winner).value_or(c.distance);
        // The ratio of the nearest view to the runner-up category's nearest view.
        const double ratio = c.candidates.size() > 1 && c.candidates[1].distance > 0
                                 ? c.distance / c.candidates[1].distance
                                 : 1.0;
        const bool is_known = known.count(asked[i]->category) > 0;
        const bool right = c.known && c.category == asked[i]->category;
        r.correct += right;
        r.unknown += !c.known;
        if (is_known) {
          r.known_correct += right;
          r.known_unknown += !c.known;
          known_scores.push_back(c.distance);
          known_novelty.push_back(novelty);
          known_ratio.push_back(ratio);
        } else {
          r.new_unknown += !c.known;
          new_scores.push_back(c.distance);
          new_novelty.push_back(novelty);
          new_ratio.push_back(ratio);
        }
      }
      Progress("recognize", end, queries.size());
    }
    r.auroc = Auroc(new_scores, known_scores);
    r.auroc_novelty = Auroc(new_novelty, known_novelty);
    r.auroc_ratio = Auroc(new_ratio, known_ratio);
    return r;
  }

  std::string Describe() const {
    std::ostringstream os;
    os << "encoder " << encoder_.fingerprint() << "; stored frames " << StoredFramesName(frames_)
       << "; vote " << VoteRuleName(rule_.vote) << " of " << rule_.neighbours
       << "; unknown distance " << unknown_ << "; cleanup "
       << (o_.cleanup ? "max_points=" + std::to_string(cleanup_.max_points) +
                            " outlier_neighbours=" + std::to_string(cleanup_.outlier_neighbours) +
                            " outlier_stddev=" + Num(cleanup_.outlier_stddev) +
                            " cluster_tolerance=" + Num(cleanup_.cluster_tolerance) +
                            " keep_fraction=" + Num(cleanup_.cluster_keep_fraction) +
                            " smoothing=" + Num(cleanup_.smoothing_radius)
                      : std::string("off"))
       << (o_.validation ? "; VALIDATION (test objects from the train split)" : "")
       << "; camera views " << o_.camera_views << "; frame up " << UpDirectionText(o_.frame.up)
       << "; open set "
       << (o_.calibrated
               ? "calibrated q=" + Num(o_.open_set.quantile) + " margin=" + Num(o_.open_set.margin)
               : std::string("distance"));
    return os.str();
  }

 private:
  static constexpr std::size_t kChunk = 16;

  void Progress(const char* what, std::size_t done, std::size_t total) const {
    if (o_.progress && (done == total || done % 256 < kChunk)) {
      std::cerr << "\r" << what << " " << done << "/" << total << "   " << std::flush;
      if (done == total) std::cerr << "\n";
    }
  }

  const SensorOptions& o_;
  const Encoder& encoder_;
  CleanupOptions cleanup_;
  StoredFrames frames_;
  NeighbourRule rule_;
  float unknown_;
  CloudCache clouds_;
};

}  // namespace

int SensorCommand(int argc, char** argv) {
  SensorOptions o;
  std::string rows = "clean,noise,partial,partial-taught-partial,outliers";
  try {
    for (int i = 2; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      if (a == "--manifest") {
        o.manifest = value();
      } else if (a == "--encoder") {
        o.encoder.kind = value();
      } else if (a == "--rows") {
        rows = value();
      } else if (a == "--train-per-class") {
        o.train_per_class = FlagNumber<std::size_t>(a, value());
      } else if (a == "--test-per-class") {
        o.test_per_class = FlagNumber<std::size_t>(a, value());
      } else if (a == "--seeds") {
        o.seeds.clear();
        for (const std::string& s : SplitList(value()))
          o.seeds.push_back(FlagNumber<std::uint64_t>(a, s));
      } else if (a == "--known") {
        o.known = FlagNumber<std::size_t>(a, value());
      } else if (a == "--no-cleanup") {
        o.cleanup = false;
      } else if (a == "--validation") {
        o.validation = true;
      } else if (ParseKeyFlag(CleanupKeys(), {}, a, value, o.cleanup_options)) {
      } else if (a == "--frame-up" || a == "--up") {
        StatusOr<std::optional<Eigen::Vector3d>> up = ParseUpDirection(value());
        if (!up.ok()) throw std::invalid_argument(up.status().message());
        // The variants' cameras look at ModelNet10's models from above along z.
        if (*up && ((*up)->normalized() - Eigen::Vector3d::UnitZ()).norm() > 1e-9) {
          throw std::invalid_argument(
              "--up: ModelNet10's models stand on z, and the variants' "
              "cameras look from above along it: 0,0,1 or none");
        }
        o.frame.up = *up;
      } else if (a == "--camera-views") {
        o.camera_views = FlagNumber<std::size_t>(a, value());
      } else if (a == "--neighbours") {
        o.neighbours = FlagNumber<std::size_t>(a, value());
      } else if (a == "--vote") {
        StatusOr<VoteRule> v = ParseVoteRule(value());
        if (!v.ok()) throw std::invalid_argument(v.status().message());
        o.vote = *v;
      } else if (a == "--unknown-distance") {
        o.unknown_distance = FlagNumber<float>(a, value());
      } else if (a == "--open-set") {
        const std::string v = value();
        if (v != "calibrated" && v != "distance") {
          throw std::invalid_argument("--open-set is calibrated or distance, not " + v);
        }
        o.calibrated = v == "calibrated";
      } else if (ParseKeyFlag(OpenSetKeys(), kOpenSetAliases, a, value, o.open_set)) {
      } else if (a == "--json") {
        o.json = true;
      } else if (a == "--quiet") {
        o.progress = false;
      } else if (a == "--help" || a == "-h") {
        std::cout << SensorUsageText();
        return 0;
      } else if (!ParseEncoderFlag(a, value, o.encoder)) {
        return SensorUsage("unknown option '" + a + "'");
      }
    }
    for (const std::string& name : SplitList(rows)) {
      StatusOr<Row> r = ParseRow(name);
      if (!r.ok()) throw std::invalid_argument(r.status().message());
      o.rows.push_back(*r);
    }
  } catch (const std::exception& e) {
    return SensorUsage(e.what());
  }
  if (o.manifest.empty()) return SensorUsage("--manifest is required");
  if (o.rows.empty()) return SensorUsage("--rows names no row");
  StatusOr<std::vector<ManifestEntry>> manifest = ReadManifest(o.manifest);
  if (!manifest.ok()) return SensorUsage(manifest.status().message());
  StatusOr<std::unique_ptr<Encoder>> encoder = MakeEncoder(o.encoder);
  if (!encoder.ok()) return SensorUsage(encoder.status().message());

  Evaluation evaluation(o, **encoder);
  std::vector<RowResult> results;
  for (const Row& row : o.rows) {
    for (std::uint64_t seed : o.seeds) {
      StatusOr<RowResult> r = evaluation.Run(*manifest, row, seed);
      if (!r.ok()) {
        std::cerr << "orthonet-eval sensor: " << r.status().message() << "\n";
        return 1;
      }
      results.push_back(*r);
    }
  }

  if (o.json) {
    nlohmann::json j;
    j["settings"] = evaluation.Describe();
    j["train_per_class"] = o.train_per_class;
    j["test_per_class"] = o.test_per_class;
    j["known"] = o.known;
    for (const RowResult& r : results) {
      j["rows"].push_back({{"row", r.row},
                           {"seed", r.seed},
                           {"taught_views", r.taught_views},
                           {"test", r.test},
                           {"correct", r.correct},
                           {"accuracy", r.accuracy()},
                           {"refused", r.refused},
                           {"unknown", r.unknown},
                           {"known_test", r.known_test},
                           {"known_correct", r.known_correct},
                           {"known_unknown", r.known_unknown},
                           {"new_test", r.new_test},
                           {"new_unknown", r.new_unknown},
                           {"auroc", r.auroc},
                           {"auroc_novelty", r.auroc_novelty},
                           {"auroc_ratio", r.auroc_ratio},
                           {"novelty_threshold", r.threshold},
                           {"points_sent", r.points_sent},
                           {"points_kept", r.points_kept}});
    }
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << evaluation.Describe() << "\n";
  std::cout << std::fixed << std::setprecision(3);
  std::map<std::string, std::pair<double, int>> mean;
  for (const RowResult& r : results) {
    std::cout << std::left << std::setw(24) << r.row << " seed " << r.seed << "  accuracy "
              << r.accuracy() << "  (" << r.correct << "/" << r.test << ", refused " << r.refused
              << ", unknown " << r.unknown << ", taught views " << r.taught_views
              << ", cleanup kept "
              << 100.0 * static_cast<double>(r.points_kept) /
                     static_cast<double>(std::max<std::size_t>(r.points_sent, 1))
              << "% of points)";
    if (o.known > 0) {
      std::cout << "  known acc "
                << (r.known_test ? static_cast<double>(r.known_correct) / r.known_test : 0)
                << "  AUROC distance " << r.auroc << " novelty " << r.auroc_novelty << " ratio "
                << r.auroc_ratio << " (threshold " << r.threshold << ")  new->unknown "
                << (r.new_test ? static_cast<double>(r.new_unknown) / r.new_test : 0)
                << "  known->unknown "
                << (r.known_test ? static_cast<double>(r.known_unknown) / r.known_test : 0);
    }
    std::cout << "\n";
    mean[r.row].first += r.accuracy();
    mean[r.row].second += 1;
  }
  if (o.seeds.size() > 1) {
    for (const Row& row : o.rows) {
      std::cout << "mean " << row.name << ": " << mean[row.name].first / mean[row.name].second
                << "\n";
    }
  }
  return 0;
}

}  // namespace orthonet
