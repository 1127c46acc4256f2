// Evidence over a track: the views of one object seen over time (a turntable, a robot driving
// past, a person turning it by hand) answer together. Each view keeps its scores for every
// category (InstanceMemory::ScoreCategories); the track's answer fuses them. A single partial
// view is often ambiguous; most of a track's views are not, and averaging per-category scores
// lets the clear views outweigh the ambiguous ones. The rule and the unknown decision over
// several views were chosen on validation: docs/results/tracks.md.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "orthonet/core/memory/instance_memory.h"
#include "orthonet/core/memory/open_set.h"
#include "orthonet/core/status.h"

namespace orthonet {

enum class TrackFusion {
  // Every category's score (the vote rule's: its local mean, or its nearest view) averaged over
  // the track's views; the smallest mean wins.
  kMeanScore,
  // Each view's own answer is a vote; ties go to the smaller mean score.
  kVote,
  // Each view's scores over its own best score, averaged: every view weighs the same however far
  // it is from everything (a poor partial view's large distances do not dominate).
  kMeanRatio,
  // Each view's novelty for every category (its distance over the category's own spread,
  // open_set.h), averaged; the mean score where the memory is not calibrated.
  kMeanNovelty,
  // Every category's best score over the views: the view that matches a taught view best
  // decides (the viewpoint nearest one the memory was taught from).
  kBestView,
};

const char* TrackFusionName(TrackFusion fusion);
std::optional<TrackFusion> ParseTrackFusion(std::string_view name);

// One view of a track as the memory saw it.
struct ViewEvidence {
  std::vector<CategoryScore> categories;  // every category holding views
};

struct TrackFusionOptions {
  TrackFusion fusion = TrackFusion::kMeanScore;
  // Rank categories by their local mean (vote_rule local-mean with neighbours > 1) rather than
  // by their nearest view.
  bool rank_by_mean = true;
};

// The track's answer from its views' evidence (all taken on the same memory version).
// Categories are ranked by the fused score; each candidate reports the mean over the views of
// its nearest-view distance and the nearest stored view any of them saw. The novelty is the mean
// over the views of each one's novelty for the winner; with a calibration it turns the object
// away as a single view's would (open_set.h: above the threshold, the winner holding objects
// enough, no view near a taught one); without one the mean nearest distance is compared with
// unknown_distance (0: never unknown).
Classification FuseTrack(std::span<const ViewEvidence* const> views,
                         const OpenSetCalibration* calibration, std::size_t top_k,
                         float unknown_distance, const TrackFusionOptions& options);

}  // namespace orthonet
