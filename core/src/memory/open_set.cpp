#include "orthonet/core/memory/open_set.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace orthonet {
namespace {

float Median(std::vector<float> v) {
  if (v.empty()) return 0;
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

void OpenSetCalibration::MarkChanged(std::string_view category) { changed_.emplace_back(category); }

void OpenSetCalibration::MarkAllChanged() { all_changed_ = true; }

void OpenSetCalibration::Refresh(const InstanceMemory& memory) {
  if (all_changed_) {
    loo_.clear();
    nearest_scale_.clear();
    objects_.clear();
    changed_ = memory.CategoryNames();
  }
  for (const std::string& c : changed_) {
    if (const std::size_t objects = memory.CategoryObjects(c); objects > 0) {
      objects_[c] = objects;
    } else {
      objects_.erase(c);
    }
    // One leave-one-out pass gives both: the mean over `neighbours` and the nearest alone.
    const std::vector<std::vector<float>> nearest =
        memory.LeaveOneOutDistances(c, options_.sample_per_category, options_.neighbours);
    if (nearest.empty()) {
      loo_.erase(c);
      nearest_scale_.erase(c);
      continue;
    }
    std::vector<float> means, firsts;
    for (const std::vector<float>& d : nearest) {
      double sum = 0;
      for (float x : d) sum += x;
      means.push_back(static_cast<float>(sum / static_cast<double>(d.size())));
      firsts.push_back(d.front());
    }
    loo_[c] = std::move(means);
    nearest_scale_[c] = Median(std::move(firsts));
  }
  changed_.clear();
  all_changed_ = false;
  grouped_ = false;
  for (const auto& [c, objects] : objects_)
    grouped_ = grouped_ || objects < memory.CategoryViews(c);
  scale_.clear();
  std::vector<float> scales;
  for (const auto& [c, d] : loo_) {
    const float s = Median(d);
    if (s > 0) {
      scale_[c] = s;
      scales.push_back(s);
    }
  }
  fallback_scale_ = Median(scales);
  std::vector<float> novelty;
  for (const auto& [c, d] : loo_) {
    auto it = scale_.find(c);
    if (it == scale_.end()) continue;
    for (float x : d) novelty.push_back(x / it->second);
  }
  threshold_ = 0;
  if (!novelty.empty()) {
    // The split-conformal rank, ceil((n + 1) q) of n: with few views (three per category: 30
    // novelties) the plain empirical quantile sits below the true one, and more objects like the
    // taught ones than 1 - q came out unknown. It tends to the plain quantile as the memory grows.
    std::sort(novelty.begin(), novelty.end());
    const auto rank = static_cast<std::size_t>(
        std::ceil(options_.quantile * static_cast<double>(novelty.size() + 1)));
    const std::size_t at = rank == 0 ? 0 : rank - 1;
    threshold_ = static_cast<float>(options_.margin * novelty[std::min(at, novelty.size() - 1)]);
  }
}

bool OpenSetCalibration::CategoryCanTurnAway(std::string_view category) const {
  auto it = objects_.find(std::string(category));
  return it != objects_.end() && CanTurnAway(it->second);
}

bool OpenSetCalibration::NearATaughtView(std::string_view category, float nearest) const {
  auto it = nearest_scale_.find(std::string(category));
  return it != nearest_scale_.end() && nearest <= it->second;
}

std::size_t OpenSetCalibration::MinViewsToDecide(double quantile) {
  if (!(quantile < 1)) return std::numeric_limits<std::size_t>::max();
  // n + 1 >= 1 / (1 - q), with a little slack so that 0.95 gives 19, not 20 from rounding.
  return static_cast<std::size_t>(std::max(1.0, std::ceil(1.0 / (1.0 - quantile) - 1 - 1e-9)));
}

std::optional<float> OpenSetCalibration::Novelty(std::string_view category, float distance) const {
  if (!(threshold_ > 0)) return std::nullopt;
  auto it = scale_.find(std::string(category));
  const float scale = it != scale_.end() ? it->second : fallback_scale_;
  if (!(scale > 0)) return std::nullopt;
  return distance / scale;
}

Classification ClassifyOpenSet(const InstanceMemory& memory, const OpenSetCalibration* calibration,
                               std::span<const float> query, std::size_t top_k,
                               float unknown_distance, std::size_t neighbours, VoteRule rule) {
  const bool calibrated = calibration && calibration->calibrated();
  Classification c =
      memory.Classify(query, top_k, calibrated ? 0.0f : unknown_distance, neighbours, rule);
  if (!calibrated || !c.known) return c;
  const float d = calibration->neighbours() > 1
                      ? memory.DistanceToCategory(query, c.category, calibration->neighbours())
                      : c.distance;
  const std::optional<float> novelty = calibration->Novelty(c.category, d);
  if (!novelty) return c;
  c.novelty = *novelty;
  if (*novelty > calibration->threshold() && calibration->CategoryCanTurnAway(c.category) &&
      !calibration->NearATaughtView(c.category, c.distance)) {
    c.known = false;
    c.category = "unknown";
    c.confidence = 0;
  }
  return c;
}

Status OpenSetOptions::Validate() const {
  if (!(quantile > 0 && quantile <= 1)) {
    return InvalidArgument("unknown_quantile must be above 0 and at most 1");
  }
  if (!(std::isfinite(margin) && margin > 0)) {
    return InvalidArgument("the open set's margin must be a number above 0");
  }
  if (sample_per_category < 1 || neighbours < 1) {
    return InvalidArgument("the open set needs at least 1 sample per category and 1 neighbour");
  }
  return Status::Ok();
}

}  // namespace orthonet
