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

// A category's evidence over the views that saw it.
struct Fused {
  std::size_t seen = 0;  // track views that scored it
  double sum = 0;        // of the views' contributions (the fusion's per-view score)
  float best = std::numeric_limits<float>::infinity();  // the smallest contribution
  double nearest = 0;
  float min_nearest = std::numeric_limits<float>::infinity();
  std::uint64_t nearest_view = 0;
  std::size_t votes = 0;
  float mean_nearest() const { return static_cast<float>(nearest / static_cast<double>(seen)); }
};

}  // namespace

Classification FuseTrack(std::span<const ViewEvidence* const> views,
                         const OpenSetCalibration* calibration, std::size_t top_k,
                         float unknown_distance, const TrackFusionOptions& options) {
  Classification out;
  std::map<std::string, Fused> fused;
  const bool calibrated = calibration && calibration->calibrated();
  // The score a view's answer ranks categories by.
  auto rank = [&](const CategoryScore& c) {
    return options.rank_by_mean ? c.rank_mean : c.nearest;
  };
  for (const ViewEvidence* v : views) {
    const CategoryScore* own = nullptr;  // this view's own answer: its vote, its best score
    for (const CategoryScore& c : v->categories) {
      const float s = rank(c);
      if (!own || s < rank(*own) || (s == rank(*own) && c.category < own->category)) own = &c;
    }
    if (!own) continue;
    const float view_best = rank(*own);
    ++fused[own->category].votes;
    for (const CategoryScore& c : v->categories) {
      Fused& f = fused[c.category];
      ++f.seen;
      const float s = rank(c);
      float contribution = s;
      if (options.fusion == TrackFusion::kMeanRatio) {
        contribution = view_best > 0 ? s / view_best : 1.0f;
      } else if (options.fusion == TrackFusion::kMeanNovelty && calibrated) {
        contribution = calibration->Novelty(c.category, c.novelty_mean).value_or(s);
      }
      f.sum += contribution;
      f.best = std::min(f.best, contribution);
      f.nearest += c.nearest;
      if (c.nearest < f.min_nearest) {
        f.min_nearest = c.nearest;
        f.nearest_view = c.nearest_view;
      }
    }
  }
  // The fused score: the best view's under kBestView, else the mean over the views.
  auto score = [&](const Fused& f) {
    return options.fusion == TrackFusion::kBestView
               ? f.best
               : static_cast<float>(f.sum / static_cast<double>(f.seen));
  };
  if (fused.empty()) return out;

  std::vector<const std::pair<const std::string, Fused>*> ranked;
  for (const auto& entry : fused) ranked.push_back(&entry);
  const bool vote = options.fusion == TrackFusion::kVote;
  // Ties broken by name so that answers do not depend on the order categories were taught.
  std::sort(ranked.begin(), ranked.end(), [&](const auto* a, const auto* b) {
    if (vote && a->second.votes != b->second.votes) return a->second.votes > b->second.votes;
    const float sa = score(a->second), sb = score(b->second);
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
        !(n && out.novelty > calibration->threshold() && calibration->CategoryCanTurnAway(winner) &&
          !calibration->NearATaughtView(winner, w.min_nearest));
  } else {
    out.known = unknown_distance <= 0 || out.distance <= unknown_distance;
  }
  if (!out.known) return out;
  out.category = winner;
  const float s1 = score(w);
  const float s2 = ranked.size() > 1                       ? score(ranked[1]->second)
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
