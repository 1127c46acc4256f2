#include "orthonet/core/memory/track_fusion.h"

#include <algorithm>
#include <limits>
#include <map>

namespace orthonet {

const char* TrackFusionName(TrackFusion fusion) {
  switch (fusion) {
    case TrackFusion::kVote:
      return "vote";
    case TrackFusion::kMeanRatio:
      return "ratio";
    case TrackFusion::kMeanNovelty:
      return "novelty";
    case TrackFusion::kBestView:
      return "best";
    case TrackFusion::kMeanScore:
      break;
  }
  return "mean";
}

std::optional<TrackFusion> ParseTrackFusion(std::string_view name) {
  for (TrackFusion f : {TrackFusion::kMeanScore, TrackFusion::kVote, TrackFusion::kMeanRatio,
                        TrackFusion::kMeanNovelty, TrackFusion::kBestView}) {
    if (name == TrackFusionName(f)) return f;
  }
  return std::nullopt;
}

namespace {

// A category's evidence summed over the views that saw it.
struct Fused {
  std::size_t views = 0;  // stored views of the category
  std::size_t seen = 0;   // track views that scored it
  double score = 0, nearest = 0, novelty_mean_sum = 0;
  float best = std::numeric_limits<float>::infinity();  // kBestView
  float min_nearest = std::numeric_limits<float>::infinity();
  std::uint64_t nearest_view = 0;
  std::size_t votes = 0;
  float mean_score() const {
    return best_view ? best : static_cast<float>(score / static_cast<double>(seen));
  }
  bool best_view = false;
  float mean_nearest() const { return static_cast<float>(nearest / static_cast<double>(seen)); }
};

}  // namespace

Classification FuseTrack(std::span<const ViewEvidence* const> views,
                         const OpenSetCalibration* calibration, std::size_t top_k,
                         float unknown_distance, const TrackFusionOptions& options) {
  Classification out;
  std::map<std::string, Fused> fused;
  const bool calibrated = calibration && calibration->calibrated();
  for (const ViewEvidence* v : views) {
    const CategoryScore* own = nullptr;  // this view's own winner, for the vote
    float view_best = std::numeric_limits<float>::infinity();
    for (const CategoryScore& c : v->categories) {
      view_best = std::min(view_best, options.rank_by_mean ? c.rank_mean : c.nearest);
    }
    for (const CategoryScore& c : v->categories) {
      Fused& f = fused[c.category];
      f.views = c.views;
      ++f.seen;
      const float s = options.rank_by_mean ? c.rank_mean : c.nearest;
      if (options.fusion == TrackFusion::kMeanRatio) {
        f.score += view_best > 0 ? s / view_best : 1.0f;
      } else if (options.fusion == TrackFusion::kMeanNovelty && calibrated) {
        f.score += calibration->Novelty(c.category, c.novelty_mean).value_or(s);
      } else {
        f.score += s;
      }
      f.best_view = options.fusion == TrackFusion::kBestView;
      f.best = std::min(f.best, s);
      f.nearest += c.nearest;
      if (c.nearest < f.min_nearest) {
        f.min_nearest = c.nearest;
        f.nearest_view = c.nearest_view;
      }
      const float own_score = own ? (options.rank_by_mean ? own->rank_mean : own->nearest) : 0;
      if (!own || s < own_score || (s == own_score && c.category < own->category)) own = &c;
    }
    if (own) ++fused[own->category].votes;
  }
  if (fused.empty()) return out;

  std::vector<const std::pair<const std::string, Fused>*> ranked;
  for (const auto& entry : fused) ranked.push_back(&entry);
  const bool vote = options.fusion == TrackFusion::kVote;
  // Ties broken by name so that answers do not depend on the order categories were taught.
  std::sort(ranked.begin(), ranked.end(), [&](const auto* a, const auto* b) {
    if (vote && a->second.votes != b->second.votes) return a->second.votes > b->second.votes;
    const float sa = a->second.mean_score(), sb = b->second.mean_score();
    return sa != sb ? sa < sb : a->first < b->first;
  });
  for (std::size_t i = 0; i < ranked.size() && i < std::max<std::size_t>(top_k, 1); ++i) {
    out.candidates.push_back(
        {ranked[i]->first, ranked[i]->second.mean_nearest(), ranked[i]->second.nearest_view});
  }
  const std::string& winner = ranked[0]->first;
  const Fused& w = ranked[0]->second;
  out.distance = w.mean_nearest();

  if (calibrated) {
    // Each view's novelty for the winner, averaged.
    double sum = 0;
    std::size_t n = 0;
    for (const ViewEvidence* v : views) {
      for (const CategoryScore& c : v->categories) {
        if (c.category != winner) continue;
        if (std::optional<float> nov = calibration->Novelty(winner, c.novelty_mean)) {
          sum += *nov;
          ++n;
        }
      }
    }
    out.novelty = n ? static_cast<float>(sum / static_cast<double>(n)) : 0.0f;
    out.known =
        !(n && out.novelty > calibration->threshold() && calibration->CanTurnAway(w.views) &&
          !calibration->NearATaughtView(winner, w.min_nearest));
  } else {
    out.known = unknown_distance <= 0 || out.distance <= unknown_distance;
  }
  if (!out.known) return out;
  out.category = winner;
  const float s1 = w.mean_score();
  const float s2 = ranked.size() > 1                       ? ranked[1]->second.mean_score()
                   : (!calibrated && unknown_distance > 0) ? unknown_distance
                                                           : std::numeric_limits<float>::infinity();
  if (s2 == std::numeric_limits<float>::infinity()) {
    out.confidence = 1.0f;
  } else if (s2 > 0) {
    out.confidence = std::clamp(1.0f - s1 / s2, 0.0f, 1.0f);
  }
  return out;
}

}  // namespace orthonet
