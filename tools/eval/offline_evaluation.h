// Offline evaluation (paper section V-A): the train split becomes the memory, every test object is
// classified by its nearest stored view(s); instance and class accuracy, confusion, time per stage.
// Objects are encoded once; every combination of pooling (CNN only), normalisation, distance, vote
// rule and k is then evaluated on the same features, so a grid costs one CNN pass.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "classifier_evaluation.h"
#include "manifest.h"
#include "orthonet/core/encoders/encoder.h"
#include "orthonet/core/encoders/pooling.h"
#include "orthonet/core/geometry/object_cleanup.h"
#include "orthonet/core/geometry/reference_frame.h"
#include "orthonet/core/memory/descriptor_matrix.h"
#include "orthonet/core/memory/distance.h"
#include "orthonet/core/memory/vote_rule.h"

namespace orthonet {

enum class Normalization { kNone, kL1, kL2, kSqrt };
const char* NormalizationName(Normalization n);
StatusOr<Normalization> ParseNormalization(const std::string& name);

struct OfflineOptions {
  std::vector<Pooling> poolings = {Pooling::kConcat};  // CNN only; ignored for GOOD
  std::vector<Normalization> normalizations = {Normalization::kNone};
  std::vector<DistanceKind> distances = {DistanceKind::kChiSquared};
  std::vector<std::size_t> ks = {1};
  // With an augmented memory k counts train objects, not frames: each object is ranked by its
  // nearest frame.
  std::vector<VoteRule> votes = {VoteRule::kMajority};
  // Also score every configuration by leave-one-out on the train split (each train object, in its
  // own frame, against all the others): a choice among configurations that never looks at test.
  bool leave_one_out = false;
  // How the memory holds the train descriptors (float16: what the daemon's memory_precision does).
  DescriptorPrecision precision = DescriptorPrecision::kFloat32;
  std::size_t limit_per_class = 0;  // 0 = all
  unsigned threads = 2;             // loading/framing threads (the CNN has its own threads)
  bool progress = true;             // progress on stderr
  // If set: the encoded features of every object are kept in this file and reused by later runs
  // with the same encoder fingerprint (so a new grid of pooling/distance/k costs no CNN pass).
  std::string cache_path;
  // If set: the pooled descriptors of the first pooling of the grid (train and test, before any
  // normalisation) are written to this file (format: ExportDescriptors in the .cpp), e.g. for
  // orthonet_index_benchmark. An augmented memory is written one train row per stored frame.
  std::string export_path;
  // Store every train object under all four sign choices of its frame (4 views per object).
  bool augment_signs = false;
  bool augment_mirror = false;  // with augment_signs: also the four mirror images
  bool augment_swaps = false;   // with augment_signs: also the four with X and Y swapped
  AxisSignRule sign_rule = AxisSignRule::kPearsonPerAxis;  // object frame (CNN encoder)
  std::optional<Eigen::Vector3d> up;  // set: upright frames (ComputeUprightFrame)
  // 0: every object as stored. Otherwise objects with more points are thinned to this many
  // (ThinCloud) before anything else, to measure how accuracy depends on the cloud's density.
  std::size_t points_per_object = 0;
  // Clean every object as the daemon does (object_cleanup.h; default: as stored).
  CleanupOptions cleanup;
  // Also train the paper's classifier on each pooling's train descriptors and score it
  // (classifier_evaluation.h).
  std::optional<ClassifierEvaluation> classifier;
};

// Keeps `count` of the cloud's points, spread evenly over its point order (index i * size / count):
// a uniform random subset when, as in the shared ModelNet10, the points are stored in random
// order. A cloud of at most `count` points, a `count` of 0 and a cloud whose colours do not match
// its points (which validation refuses) are returned as they are.
PointCloud ThinCloud(PointCloud cloud, std::size_t count);

struct StageTimes {  // mean ms per object
  double load = 0, frame = 0, render = 0, cnn = 0, pool = 0, encode = 0, search = 0;
};

struct ConfigResult {
  std::string pooling, normalization, distance, vote;
  std::size_t k = 1;
  double loo_aia = -1, loo_aca = -1;  // leave-one-out on train; -1 when not run
  std::size_t test = 0, correct = 0;
  double aia = 0;  // instance accuracy: correct / test
  double aca = 0;  // mean over categories of per-category accuracy
  std::map<std::string, double> per_class;
  std::vector<std::vector<int>> confusion;  // [true][predicted], in `categories` order
  double nn_p50 = 0, nn_p95 = 0, nn_p99 = 0, nn_max = 0;  // nearest-view distance of test objects
  double search_ms = 0;
};

struct OfflineResult {
  std::string encoder;
  std::size_t train = 0, test = 0, skipped = 0;
  std::vector<std::string> categories;
  std::vector<ConfigResult> configs;  // in grid order; configs[0] is the first of every list
  // With options.classifier: one score per pooling, in grid order.
  std::vector<std::pair<std::string, ClassifierScore>> classifier_scores;
  StageTimes times;
};

StatusOr<OfflineResult> RunOffline(const std::vector<ManifestEntry>& manifest,
                                   const Encoder& encoder, const OfflineOptions& options);

}  // namespace orthonet
