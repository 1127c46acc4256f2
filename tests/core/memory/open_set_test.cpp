// The open-set calibration on synthetic memories whose geometry is known: two tight categories,
// a query of neither, a query of one, a taught view unlike the rest of its category.
#include "orthonet/core/memory/open_set.h"

#include <gtest/gtest.h>

#include "two_rings.h"

#include <algorithm>
#include <limits>
#include <random>

namespace orthonet {
namespace {

using testing::TwoRings;

TEST(OpenSet, AQueryFarFromEveryCategoryIsUnknownAndOneLikeTheTaughtIsKnown) {
  InstanceMemory m = TwoRings(40);
  OpenSetCalibration cal;
  cal.Refresh(m);
  ASSERT_TRUE(cal.calibrated());
  EXPECT_GT(cal.threshold(), 0.5f);
  const std::vector<float> like_a = {0.7f, 0.7f}, between = {5.0f, 0.0f};
  const Classification known = ClassifyOpenSet(m, &cal, like_a, 3, 0, 1, VoteRule::kMajority);
  EXPECT_TRUE(known.known);
  EXPECT_EQ(known.category, "a");
  EXPECT_GT(known.novelty, 0.0f);
  EXPECT_LT(known.novelty, cal.threshold());
  const Classification unknown = ClassifyOpenSet(m, &cal, between, 3, 0, 1, VoteRule::kMajority);
  EXPECT_FALSE(unknown.known);
  EXPECT_EQ(unknown.category, "unknown");
  EXPECT_GT(unknown.novelty, cal.threshold());
  ASSERT_EQ(unknown.candidates.size(), 2u);  // the raw scores are still there
  // Without calibration the absolute distance decides, as Classify does.
  EXPECT_TRUE(ClassifyOpenSet(m, nullptr, between, 3, 0, 1, VoteRule::kMajority).known);
  EXPECT_FALSE(ClassifyOpenSet(m, nullptr, between, 3, 2.0f, 1, VoteRule::kMajority).known);
}

TEST(OpenSet, ATaughtViewIsKnownEvenWhenItIsUnlikeTheRestOfItsCategory) {
  InstanceMemory m = TwoRings(40);
  m.Add(999, "a", std::vector<float>{0.0f, 4.0f});  // far from a's ring
  OpenSetCalibration cal;
  cal.Refresh(m);
  const Classification c =
      ClassifyOpenSet(m, &cal, std::vector<float>{0.0f, 4.0f}, 3, 0, 1, VoteRule::kMajority);
  EXPECT_TRUE(c.known);
  EXPECT_EQ(c.category, "a");
}

// The threshold is the novelty of conformal rank ceil((n + 1) q) of the n stored views': with
// 30 views at q = 0.95 that is the largest (the plain empirical quantile took the second).
TEST(OpenSet, TheThresholdIsTheConformalRankOfTheStoredViewsNovelties) {
  InstanceMemory m = TwoRings(15);
  OpenSetCalibration cal;
  cal.Refresh(m);
  std::vector<float> novelty;
  for (const char* c : {"a", "b"}) {
    std::vector<float> means;
    for (const std::vector<float>& d : m.LeaveOneOutDistances(c, 32, 3)) {
      double sum = 0;  // as Refresh sums
      for (float x : d) sum += x;
      means.push_back(static_cast<float>(sum / static_cast<double>(d.size())));
    }
    std::vector<float> sorted = means;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const float scale = sorted[sorted.size() / 2];
    for (float x : means) novelty.push_back(x / scale);
  }
  ASSERT_EQ(novelty.size(), 30u);
  std::sort(novelty.begin(), novelty.end());
  ASSERT_LT(novelty[28], novelty[29]);
  EXPECT_FLOAT_EQ(cal.threshold(), novelty[29]);
  OpenSetCalibration lower({.quantile = 0.75});
  lower.Refresh(m);
  EXPECT_FLOAT_EQ(lower.threshold(), novelty[23]);  // rank ceil(31 x 0.75) = 24 (plain: 22)
  OpenSetCalibration top({.quantile = 1.0});
  top.Refresh(m);
  EXPECT_FLOAT_EQ(top.threshold(), novelty[29]);  // a rank beyond n takes the largest
}

TEST(OpenSet, NeedsACategoryOfTwoViewsAndFollowsChanges) {
  InstanceMemory m(2, DistanceKind::kL2);
  m.Add(1, "a", std::vector<float>{0, 0});
  m.Add(2, "b", std::vector<float>{5, 0});
  OpenSetCalibration cal;
  cal.Refresh(m);
  EXPECT_FALSE(cal.calibrated());  // one view each: nothing to calibrate on
  const std::vector<float> q = {2.5f, 0};
  EXPECT_TRUE(ClassifyOpenSet(m, &cal, q, 3, 0, 1, VoteRule::kMajority).known);
  m.Add(3, "a", std::vector<float>{0.1f, 0});
  m.Add(4, "a", std::vector<float>{0, 0.1f});
  cal.MarkChanged("a");
  cal.Refresh(m);
  ASSERT_TRUE(cal.calibrated());
  // 2.4 from a, whose views are about 0.1 apart: far beyond its spread, but three views cannot
  // turn an object away; the novelty is reported.
  Classification few = ClassifyOpenSet(m, &cal, q, 3, 0, 1, VoteRule::kMajority);
  EXPECT_TRUE(few.known);
  EXPECT_EQ(few.category, "a");
  EXPECT_GT(few.novelty, cal.threshold());
  // With 19 views (the fewest for a test at 0.95) the same object is unknown.
  for (std::uint64_t id = 5; id < 21; ++id) {
    const float t = static_cast<float>(id);
    m.Add(id, "a", std::vector<float>{0.1f * std::cos(t), 0.1f * std::sin(t)});
  }
  cal.MarkChanged("a");
  cal.Refresh(m);
  ASSERT_EQ(m.CategoryViews("a"), 19u);
  EXPECT_FALSE(ClassifyOpenSet(m, &cal, q, 3, 0, 1, VoteRule::kMajority).known);
  m.RemoveCategory("a");
  cal.MarkChanged("a");
  cal.Refresh(m);
  EXPECT_FALSE(cal.calibrated());
}

TEST(OpenSet, TheFewestViewsToTurnAnObjectAwayFollowTheQuantile) {
  EXPECT_EQ(OpenSetCalibration::MinViewsToDecide(0.95), 19u);
  EXPECT_EQ(OpenSetCalibration::MinViewsToDecide(0.9), 9u);
  EXPECT_EQ(OpenSetCalibration::MinViewsToDecide(0.99), 99u);
  EXPECT_EQ(OpenSetCalibration::MinViewsToDecide(0.5), 1u);
  EXPECT_EQ(OpenSetCalibration::MinViewsToDecide(1.0), std::numeric_limits<std::size_t>::max());
}

// Views of one object (a turntable's frames) are the same thing seen again: taught as views of
// their own, twenty near-identical frames per object make a category's spread that of one
// object, and a new instance looks new; taught as objects, its spread is between objects, and
// the category turns an object away only with 19 objects (not 19 views).
TEST(OpenSet, TheViewsOfOneObjectAreLeftOutTogetherAndCountOnce) {
  // `objects` objects per category on a ring of radius 1 around the category's centre, each seen
  // `frames` times within 0.01 of its place.
  auto turntables = [](std::size_t objects, std::size_t frames, bool named) {
    InstanceMemory m(2, DistanceKind::kL2);
    std::uint64_t id = 1;
    for (const auto& [name, cx] : {std::pair{"a", 0.0f}, std::pair{"b", 20.0f}}) {
      for (std::size_t o = 0; o < objects; ++o) {
        const float t = 6.2831853f * static_cast<float>(o) / static_cast<float>(objects);
        for (std::size_t f = 0; f < frames; ++f) {
          const float u = static_cast<float>(f);
          m.Add(id, name,
                std::vector<float>{cx + std::cos(t) + 0.01f * std::cos(u),
                                   std::sin(t) + 0.01f * std::sin(u)},
                named ? (cx > 0 ? 500 : 1) + o : 0);
          ++id;
        }
      }
    }
    return m;
  };
  // Between two of a's three objects: a new instance of a.
  const std::vector<float> new_instance = {-0.2f, 0.45f}, far = {10.0f, 8.0f};
  InstanceMemory frames = turntables(3, 20, false);
  OpenSetCalibration by_views;
  by_views.Refresh(frames);
  ASSERT_EQ(frames.CategoryObjects("a"), 60u);
  EXPECT_FALSE(ClassifyOpenSet(frames, &by_views, new_instance, 3, 0, 3, VoteRule::kLocalMean)
                   .known);  // the old rule's mistake
  InstanceMemory objects = turntables(3, 20, true);
  ASSERT_EQ(objects.CategoryObjects("a"), 3u);
  ASSERT_EQ(objects.CategoryViews("a"), 60u);
  const std::vector<std::vector<float>> loo = objects.LeaveOneOutDistances("a", 32, 3);
  ASSERT_EQ(loo.size(), 32u);
  for (const std::vector<float>& d : loo) {
    EXPECT_GT(d.front(), 1.0f);  // to the other objects, about sqrt(3) away
  }
  OpenSetCalibration by_objects;
  by_objects.Refresh(objects);
  const Classification c =
      ClassifyOpenSet(objects, &by_objects, new_instance, 3, 0, 3, VoteRule::kLocalMean);
  EXPECT_TRUE(c.known);
  EXPECT_EQ(c.category, "a");
  EXPECT_FALSE(by_objects.CategoryCanTurnAway("a"));
  // One object per category: calibrated (the absolute unknown_distance no longer decides), but
  // no object of another to measure a spread by, so nothing is turned away.
  InstanceMemory single = turntables(1, 20, true);
  OpenSetCalibration one;
  one.Refresh(single);
  EXPECT_TRUE(one.calibrated());
  EXPECT_EQ(one.threshold(), 0.0f);
  EXPECT_TRUE(ClassifyOpenSet(single, &one, far, 3, 1.0f, 3, VoteRule::kLocalMean).known);
  EXPECT_FALSE(ClassifyOpenSet(single, nullptr, far, 3, 1.0f, 3, VoteRule::kLocalMean).known);
  // 19 objects of 5 frames each: the category can decide, and a new instance between two of
  // them is known while a point far from both categories is not.
  InstanceMemory many = turntables(19, 5, true);
  OpenSetCalibration nineteen;
  nineteen.Refresh(many);
  ASSERT_EQ(many.CategoryObjects("a"), 19u);
  EXPECT_TRUE(nineteen.CategoryCanTurnAway("a"));
  const float t = 6.2831853f * 0.5f / 19.0f;
  EXPECT_TRUE(ClassifyOpenSet(many, &nineteen, std::vector<float>{std::cos(t), std::sin(t)}, 3, 0,
                              3, VoteRule::kLocalMean)
                  .known);
  EXPECT_FALSE(ClassifyOpenSet(many, &nineteen, far, 3, 0, 3, VoteRule::kLocalMean).known);
  // Removing views keeps each one's object, also for the views whose rows move into the freed
  // places (b's, the last ones): one frame of each object left is still 19 objects.
  for (std::uint64_t id = 1; id <= 95; ++id) {
    if (id % 5 != 0) many.RemoveView(id);
  }
  EXPECT_EQ(many.CategoryObjects("a"), 19u);
  EXPECT_EQ(many.CategoryViews("a"), 19u);
  EXPECT_EQ(many.CategoryObjects("b"), 19u);
  EXPECT_EQ(many.CategoryViews("b"), 95u);
  for (const std::vector<float>& d : many.LeaveOneOutDistances("b", 95, 1)) {
    EXPECT_GT(d.front(), 0.3f);  // the next object on b's ring, never its own frames
  }
}

}  // namespace
}  // namespace orthonet
