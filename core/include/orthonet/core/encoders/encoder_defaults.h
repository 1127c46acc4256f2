// What each encoder runs with when a setting is "auto": its classification rule, the frames a
// taught view is stored under, and its "unknown" threshold. One place: the encoders' default_*
// functions return these, and orthonetd's --help quotes them. Each value was chosen by a
// measurement reported in docs/results/ (modelnet10.md: leave-one-out on ModelNet10's train split
// for the rules and frames, and the calibration of the thresholds; open-ended.md), not here.
#pragma once

#include "orthonet/core/encoders/pooling.h"
#include "orthonet/core/geometry/stored_frames.h"
#include "orthonet/core/memory/vote_rule.h"

namespace orthonet {

struct EncoderDefaults {
  NeighbourRule rule;
  StoredFrames stored_frames;
};

// GOOD: the nearest view; it finds its own frame, so one stored frame.
inline constexpr EncoderDefaults kGoodDefaults{{1, VoteRule::kMajority}, StoredFrames::kObject};
// VFH: the paper's nearest view (not measured beyond it).
inline constexpr EncoderDefaults kVfhDefaults{{1, VoteRule::kMajority}, StoredFrames::kObject};
// The CNN: the local mean of the 3 nearest views, each view stored under all four sign choices of
// its frame (its images mirror with the frame).
inline constexpr EncoderDefaults kCnnDefaults{{3, VoteRule::kLocalMean}, StoredFrames::kAllSigns};

// "Unknown" beyond these distances: 1.5 x the largest nearest-view distance of a ModelNet10 test
// object to the full train memory (chi2), so that nothing of ModelNet10 is unknown. VFH has none
// (0: never unknown). The CNN's raw features are not normalised, so its scale depends on the
// pooling.
inline constexpr float kGoodUnknownDistance = 0.6f;
inline constexpr float kVfhUnknownDistance = 0.0f;
constexpr float CnnUnknownDistance(Pooling pooling) {
  switch (pooling) {
    case Pooling::kMax:
      return 170.0f;
    case Pooling::kAvg:
      return 100.0f;
    case Pooling::kConcat:
      return 620.0f;
  }
  return 0;
}

}  // namespace orthonet
