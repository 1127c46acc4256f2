// The open-set decision ("unknown"), calibrated on the memory itself. A fixed distance cannot say
// what is far: a category whose objects differ a lot (chairs) has its own views far apart, a tight
// one (monitors) close together, and the CNN's distances change scale with every setting. So each
// category's scale is the median distance of its views to their nearest views of the category's
// other objects (leave one object out), an answer's novelty is its distance over the winner's
// scale, and the threshold is a high quantile (at the conformal rank; the largest while the rank
// exceeds their number) of the stored views' own such novelties: about 1 - quantile of objects like
// the taught ones come out unknown, and a new category's objects, far from every category for its
// own spread, do. Refreshed per category as views come and go. Measured:
// docs/results/sensor_views.md. A category of few objects cannot turn an object away: with n of
// them, a conformal test at level 1 - quantile can reject nothing until n + 1 >= 1 / (1 - quantile)
// (19 at 0.95), and the few views a person teaches say little about the category's spread, so
// objects like them were answered unknown (docs/results/colour.md). Their answers are known, with
// the novelty still reported. Objects, not views: the views of one object (a turntable video, a
// track, a Teach that names its object) are the same thing seen again, so a view's leave-one-out
// distance is to the category's other objects and the count is of objects; a view taught without an
// object is one.
#pragma once

#include "orthonet/core/status.h"

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "orthonet/core/memory/instance_memory.h"

namespace orthonet {

struct OpenSetOptions {
  // Novelty above margin x this quantile of the stored views' own novelties is unknown.
  double quantile = 0.95;
  double margin = 1.0;
  // Leave-one-out views per category (spread evenly over its views): bounds the work of a
  // refresh to sample x the category's views distances.
  std::size_t sample_per_category = 32;
  // Distances are means over this many nearest views of the category (a denser estimate of
  // how far the object is from it than the nearest view alone).
  std::size_t neighbours = 3;

  // OK when every field is in its range; else INVALID_ARGUMENT naming the setting (as orthonetd
  // calls it) and what it accepts.
  Status Validate() const;
};

class OpenSetCalibration {
 public:
  explicit OpenSetCalibration(OpenSetOptions options = {})
      : options_(options), min_views_(MinViewsToDecide(options.quantile)) {}

  // The category's views changed (taught, deleted, renamed from or to): its scale is recomputed
  // at the next Refresh.
  void MarkChanged(std::string_view category);
  // Everything changed (a reload).
  void MarkAllChanged();
  // Recomputes what changed from `memory` and the threshold.
  void Refresh(const InstanceMemory& memory);

  // Whether the memory decides the unknown itself: some of its views have another object of
  // their category at a distance to measure (threshold() > 0), or some object has several views
  // (then nothing is turned away until a category has two objects apart). Else the absolute
  // unknown_distance decides, as for a memory of one view per category.
  bool calibrated() const { return threshold_ > 0 || grouped_; }
  float threshold() const { return threshold_; }
  // Whether `nearest` (a query's distance to the category's nearest view) is no farther than the
  // category's views typically are from the nearest view of another of its objects: such an
  // object is known whatever its novelty (a taught view that is unlike the rest of its category
  // is still taught). Measured between objects, this is looser than between views.
  bool NearATaughtView(std::string_view category, float nearest) const;
  // Whether a category of this many objects (InstanceMemory::CategoryObjects) has objects enough
  // (MinViewsToDecide) for its novelty to turn an object away.
  bool CanTurnAway(std::size_t category_objects) const { return category_objects >= min_views_; }
  // The same for a category by name, with its objects as counted at the last Refresh.
  bool CategoryCanTurnAway(std::string_view category) const;
  // The fewest objects of a category with which the quantile's test can reject: the smallest n
  // with n + 1 >= 1 / (1 - quantile).
  static std::size_t MinViewsToDecide(double quantile);
  // An answer's novelty: the query's mean distance to the category's `neighbours` nearest views
  // (InstanceMemory::DistanceToCategory) over the category's scale (a category with a single view
  // takes the median of the others' scales). nullopt while threshold() is 0.
  std::optional<float> Novelty(std::string_view category, float distance) const;
  std::size_t neighbours() const { return options_.neighbours; }

 private:
  OpenSetOptions options_;
  std::size_t min_views_;
  bool all_changed_ = true;
  std::vector<std::string> changed_;
  // Per category: its leave-one-object-out distances (means over `neighbours`) and their median,
  // and the median of its views' distance to the nearest view of another of its objects.
  std::unordered_map<std::string, std::vector<float>> loo_;
  std::unordered_map<std::string, float> scale_, nearest_scale_;
  std::unordered_map<std::string, std::size_t> objects_;  // per category, at the last Refresh
  float fallback_scale_ = 0;
  float threshold_ = 0;
  bool grouped_ = false;  // some category holds fewer objects than views
};

// InstanceMemory::Classify with the open-set decision: when `calibration` is calibrated, an answer
// whose novelty exceeds its threshold is unknown (and the novelty is reported); otherwise the
// absolute unknown_distance decides (0: never unknown), as Classify does.
Classification ClassifyOpenSet(const InstanceMemory& memory, const OpenSetCalibration* calibration,
                               std::span<const float> query, std::size_t top_k,
                               float unknown_distance, std::size_t neighbours, VoteRule rule);

}  // namespace orthonet
