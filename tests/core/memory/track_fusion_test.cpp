// A track's fused answer on synthetic memories whose geometry is known: one view answers as
// Classify does, clear views outweigh an ambiguous one, a vote counts views, a track far from
// everything is unknown while one near a category is known, and key views skip copies.
#include "orthonet/core/memory/track_fusion.h"

#include <gtest/gtest.h>

#include "two_rings.h"

#include <cmath>
#include <random>

#include "orthonet/core/memory/key_views.h"

namespace orthonet {
namespace {

using testing::TwoRings;

ViewEvidence Evidence(const InstanceMemory& m, std::vector<float> q) {
  return {m.ScoreCategories(q, 3, 3)};
}

Classification Fuse(const std::vector<ViewEvidence>& views, const OpenSetCalibration* cal,
                    TrackFusion fusion = TrackFusion::kMeanScore) {
  std::vector<const ViewEvidence*> p;
  for (const ViewEvidence& v : views) p.push_back(&v);
  TrackFusionOptions options;
  options.fusion = fusion;
  return FuseTrack(p, cal, 3, 0, options);
}

TEST(TrackFusion, ATrackOfOneViewAnswersAsTheViewAlone) {
  const InstanceMemory m = TwoRings(40);
  OpenSetCalibration cal;
  cal.Refresh(m);
  ASSERT_TRUE(cal.calibrated());
  for (const std::vector<float>& q : std::vector<std::vector<float>>{
           {0.7f, 0.7f}, {4.0f, 0.5f}, {5.0f, 0.0f}, {10.2f, -0.9f}, {3.0f, 30.0f}}) {
    const Classification one = ClassifyOpenSet(m, &cal, q, 3, 0, 3, VoteRule::kLocalMean);
    const Classification fused = Fuse({Evidence(m, q)}, &cal);
    EXPECT_EQ(fused.category, one.category) << q[0] << "," << q[1];
    EXPECT_EQ(fused.known, one.known);
    EXPECT_FLOAT_EQ(fused.distance, one.distance);
    EXPECT_FLOAT_EQ(fused.confidence, one.confidence);
    EXPECT_FLOAT_EQ(fused.novelty, one.novelty);
    ASSERT_EQ(fused.candidates.size(), one.candidates.size());
    for (std::size_t i = 0; i < one.candidates.size(); ++i) {
      EXPECT_EQ(fused.candidates[i].category, one.candidates[i].category);
      EXPECT_EQ(fused.candidates[i].view_id, one.candidates[i].view_id);
    }
  }
}

TEST(TrackFusion, ClearViewsOutweighAnAmbiguousOneAndAVoteCountsViews) {
  const InstanceMemory m = TwoRings(40);
  // Two views near "a", one just on b's side of the middle.
  const std::vector<ViewEvidence> track = {Evidence(m, {1.0f, 0.5f}), Evidence(m, {0.5f, 1.0f}),
                                           Evidence(m, {5.3f, 0.0f})};
  const Classification alone =
      ClassifyOpenSet(m, nullptr, std::vector<float>{5.3f, 0.0f}, 3, 0, 3, VoteRule::kLocalMean);
  EXPECT_EQ(alone.category, "b");
  const Classification mean = Fuse(track, nullptr);
  EXPECT_EQ(mean.category, "a");
  EXPECT_GT(mean.confidence, 0.3f);
  EXPECT_EQ(Fuse(track, nullptr, TrackFusion::kVote).category, "a");
  // One far view can swing a mean but not a vote of three.
  const std::vector<ViewEvidence> outlier = {Evidence(m, {1.0f, 0.5f}), Evidence(m, {0.5f, 1.0f}),
                                             Evidence(m, {30.0f, 0.0f})};
  EXPECT_EQ(Fuse(outlier, nullptr, TrackFusion::kVote).category, "a");
}

TEST(TrackFusion, ATrackFarFromEveryCategoryIsUnknownAndOneNearAKnownOneIsKnown) {
  const InstanceMemory m = TwoRings(40);
  OpenSetCalibration cal;
  cal.Refresh(m);
  const Classification far = Fuse({Evidence(m, {5.0f, 8.0f}), Evidence(m, {5.5f, 8.0f})}, &cal);
  EXPECT_FALSE(far.known);
  EXPECT_EQ(far.category, "unknown");
  EXPECT_GT(far.novelty, cal.threshold());
  const Classification near = Fuse({Evidence(m, {0.9f, 0.3f}), Evidence(m, {-0.8f, 0.5f})}, &cal);
  EXPECT_TRUE(near.known);
  EXPECT_EQ(near.category, "a");
  EXPECT_LT(near.novelty, cal.threshold());
}

TEST(TrackFusion, FusionRulesHaveNamesThatParseBack) {
  for (TrackFusion f : {TrackFusion::kMeanScore, TrackFusion::kVote, TrackFusion::kMeanRatio,
                        TrackFusion::kMeanNovelty, TrackFusion::kBestView}) {
    EXPECT_EQ(ParseTrackFusion(TrackFusionName(f)), f);
  }
  EXPECT_FALSE(ParseTrackFusion("median").has_value());
}

TEST(KeyViews, FarthestViewsArePickedAndCopiesNever) {
  const std::vector<std::vector<float>> views = {{0, 0}, {0, 0},    {0.1f, 0}, {5, 0},
                                                 {5, 0}, {4.9f, 0}, {0, 9},    {0, 9}};
  std::vector<std::span<const float>> spans(views.begin(), views.end());
  // The first view, then the farthest from it (0, 9), then the farthest from both (5, 0).
  EXPECT_EQ(SelectKeyViews(spans, DistanceKind::kL2, 3), (std::vector<std::size_t>{0, 3, 6}));
  // Asked for more than there are distinct views: the copies are left out.
  const std::vector<std::size_t> all = SelectKeyViews(spans, DistanceKind::kL2, 8);
  EXPECT_EQ(all.size(), 5u);
  EXPECT_TRUE(std::is_sorted(all.begin(), all.end()));
  EXPECT_EQ(SelectKeyViews(spans, DistanceKind::kL2, 1), (std::vector<std::size_t>{0}));
  EXPECT_TRUE(SelectKeyViews({}, DistanceKind::kL2, 3).empty());
}

}  // namespace
}  // namespace orthonet
