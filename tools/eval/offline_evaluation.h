// Offline evaluation (paper section V-A): the train split becomes the memory, every test object is
// classified by its nearest stored view; instance and class accuracy, confusion, time per stage.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "manifest.h"
#include "orthonet/core/distance.h"
#include "orthonet/core/encoder.h"
#include "orthonet/core/validation.h"

namespace orthonet {

struct OfflineOptions {
  DistanceKind distance = DistanceKind::kChiSquared;
  std::size_t limit_per_class = 0;  // 0 = all
  unsigned threads = 2;             // encoding threads
  bool progress = true;             // progress on stderr
};

struct StageTimes {
  double load_ms = 0, prepare_ms = 0, encode_ms = 0, search_ms = 0;  // per object, mean
};

struct OfflineResult {
  std::size_t train = 0, test = 0, correct = 0, skipped = 0;
  double aia = 0;  // instance accuracy: correct / test
  double aca = 0;  // mean over categories of per-category accuracy
  std::vector<std::string> categories;
  std::map<std::string, double> per_class;
  std::vector<std::vector<int>> confusion;  // [true][predicted], in `categories` order
  StageTimes times;
  // Distance of each test object to its nearest stored view: p50, p95, p99, max (to choose the
  // daemon's unknown_distance).
  double nn_p50 = 0, nn_p95 = 0, nn_p99 = 0, nn_max = 0;
};

StatusOr<OfflineResult> RunOffline(const std::vector<ManifestEntry>& manifest,
                                   const Encoder& encoder, const OfflineOptions& options);

}  // namespace orthonet
