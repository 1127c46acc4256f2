// The instance-based classifier: nearest view wins, per-category candidates, unknown threshold,
// confidence, removal; the same answers through the cluster index.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "orthonet/core/memory/descriptor_matrix.h"
#include "orthonet/core/memory/distance.h"
#include "orthonet/core/memory/instance_memory.h"

namespace orthonet {
namespace {

std::vector<float> H(float a, float b, float c) { return {a, b, c}; }

TEST(InstanceMemory, EmptyMemoryAnswersUnknown) {
  InstanceMemory m(3, DistanceKind::kChiSquared);
  const Classification c = m.Classify(H(1, 0, 0), 3, 0.5f);
  EXPECT_FALSE(c.known);
  EXPECT_EQ(c.category, "unknown");
  EXPECT_TRUE(c.candidates.empty());
}

TEST(InstanceMemory, NearestViewDecidesAndCandidatesAreRanked) {
  InstanceMemory m(3, DistanceKind::kChiSquared);
  m.Add(1, "mug", H(1, 0, 0));
  m.Add(2, "mug", H(0.9f, 0.1f, 0));
  m.Add(3, "box", H(0, 1, 0));
  m.Add(4, "can", H(0, 0, 1));
  const Classification c = m.Classify(H(0.8f, 0.2f, 0), 2, 0);
  EXPECT_TRUE(c.known);
  EXPECT_EQ(c.category, "mug");
  ASSERT_EQ(c.candidates.size(), 2u);
  EXPECT_EQ(c.candidates[0].category, "mug");
  EXPECT_EQ(c.candidates[0].view_id, 2u);
  EXPECT_EQ(c.candidates[1].category, "box");
  EXPECT_LT(c.candidates[0].distance, c.candidates[1].distance);
  EXPECT_FLOAT_EQ(c.distance, c.candidates[0].distance);
  EXPECT_NEAR(c.confidence, 1.0f - c.candidates[0].distance / c.candidates[1].distance, 1e-6);
  EXPECT_EQ(m.num_views(), 4u);
  EXPECT_EQ(m.num_categories(), 3u);
}

// A float16 memory stores a value beyond 65504 as infinity, and every chi-squared distance to it
// is NaN: such views are not found, and a query that finds none is unknown (it crashed the
// daemon before). CheckRepresentable is what keeps such values out in the first place.
TEST(InstanceMemory, ViewsAtNoFiniteDistanceAreNeverAnswered) {
  const SearchOptions f16{.precision = DescriptorPrecision::kFloat16};
  for (const VoteRule rule : {VoteRule::kMajority, VoteRule::kLocalMean}) {
    InstanceMemory m(3, DistanceKind::kChiSquared, f16);
    m.Add(1, "mug", H(1e6f, 0, 0));
    m.Add(2, "mug", H(2e6f, 0, 0));
    const Classification none = m.Classify(H(1e6f, 0, 0), 3, 0, 3, rule);
    EXPECT_FALSE(none.known);
    EXPECT_TRUE(none.candidates.empty());
    EXPECT_TRUE(m.Nearest(H(1e6f, 0, 0), 2).empty());
    EXPECT_TRUE(m.ScoreCategories(H(1e6f, 0, 0), 3, 3).empty());
    // The open set's calibration sorts these: a NaN among them broke std::sort's ordering.
    EXPECT_TRUE(m.LeaveOneOutDistances("mug", 8, 3).empty());
    m.Add(3, "box", H(0, 1, 0));
    const Classification box = m.Classify(H(0.1f, 0.9f, 0), 3, 0, 3, rule);
    EXPECT_TRUE(box.known);
    EXPECT_EQ(box.category, "box");
    ASSERT_EQ(box.candidates.size(), 1u);  // the mugs are at no distance at all
  }
}

TEST(CheckRepresentable, Float16RefusesWhatItWouldStoreAsInfinity) {
  EXPECT_TRUE(CheckRepresentable(H(65504, -65504, 0), DescriptorPrecision::kFloat16).ok());
  const Status big = CheckRepresentable(H(1, 70000, 0), DescriptorPrecision::kFloat16);
  EXPECT_EQ(big.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(big.message().find("descriptor value 1 is 70000"), std::string::npos) << big.message();
  EXPECT_TRUE(CheckRepresentable(H(1, 70000, 0), DescriptorPrecision::kFloat32).ok());
  for (const float bad : {std::nanf(""), std::numeric_limits<float>::infinity()}) {
    EXPECT_EQ(CheckRepresentable(H(0, 0, bad), DescriptorPrecision::kFloat32).code(),
              StatusCode::kInternal);
  }
}

TEST(InstanceMemory, FarQueriesAreUnknown) {
  InstanceMemory m(3, DistanceKind::kChiSquared);
  m.Add(1, "mug", H(1, 0, 0));
  const Classification near = m.Classify(H(0.95f, 0.05f, 0), 1, 0.1f);
  EXPECT_TRUE(near.known);
  EXPECT_EQ(near.category, "mug");
  // One category: confidence is measured against the unknown threshold.
  EXPECT_GT(near.confidence, 0.0f);
  const Classification far = m.Classify(H(0, 0, 1), 1, 0.1f);
  EXPECT_FALSE(far.known);
  EXPECT_EQ(far.category, "unknown");
  EXPECT_EQ(far.confidence, 0.0f);
  ASSERT_EQ(far.candidates.size(), 1u);  // still says what was nearest
  EXPECT_EQ(far.candidates[0].category, "mug");
}

TEST(InstanceMemory, TiesAreBrokenByNameNotInsertionOrder) {
  InstanceMemory a(3, DistanceKind::kChiSquared), b(3, DistanceKind::kChiSquared);
  a.Add(1, "zeta", H(1, 0, 0));
  a.Add(2, "alpha", H(1, 0, 0));
  b.Add(2, "alpha", H(1, 0, 0));
  b.Add(1, "zeta", H(1, 0, 0));
  EXPECT_EQ(a.Classify(H(1, 0, 0), 1, 0).category, "alpha");
  EXPECT_EQ(b.Classify(H(1, 0, 0), 1, 0).category, "alpha");
  EXPECT_EQ(a.Classify(H(1, 0, 0), 1, 0).confidence, 0.0f);
}

TEST(InstanceMemory, RemoveViewAndCategory) {
  InstanceMemory m(3, DistanceKind::kChiSquared);
  m.Add(1, "mug", H(1, 0, 0));
  m.Add(2, "box", H(0, 1, 0));
  m.Add(3, "mug", H(0.5f, 0.5f, 0));
  EXPECT_TRUE(m.RemoveView(1));
  EXPECT_FALSE(m.RemoveView(1));
  EXPECT_EQ(m.CategoryViews("mug"), 1u);
  EXPECT_EQ(m.Classify(H(1, 0, 0), 1, 0).candidates[0].view_id, 3u);
  EXPECT_EQ(m.RemoveCategory("mug"), 1u);
  EXPECT_EQ(m.num_categories(), 1u);
  EXPECT_EQ(m.Classify(H(1, 0, 0), 3, 0).category, "box");
}

TEST(InstanceMemory, RenameMovesOrMergesViews) {
  InstanceMemory m(3, DistanceKind::kChiSquared);
  m.Add(1, "mug", H(1, 0, 0));
  m.Add(2, "cup", H(0, 1, 0));
  m.Add(3, "box", H(0, 0, 1));
  EXPECT_EQ(m.RenameCategory("cup", "mug"), 1u);  // merge
  EXPECT_EQ(m.CategoryViews("mug"), 2u);
  EXPECT_EQ(m.CategoryViews("cup"), 0u);
  EXPECT_EQ(m.num_categories(), 2u);
  EXPECT_EQ(m.Classify(H(0, 1, 0), 3, 0).category, "mug");
  EXPECT_EQ(m.RenameCategory("box", "crate"), 1u);  // plain rename
  EXPECT_EQ(m.Classify(H(0, 0, 1), 3, 0).category, "crate");
  EXPECT_EQ(m.Classify(H(0, 0, 1), 3, 0).candidates.size(), 2u);
  EXPECT_EQ(m.RenameCategory("nothing", "x"), 0u);
}

TEST(InstanceMemory, KNearestViewsVote) {
  InstanceMemory m(3, DistanceKind::kChiSquared);
  m.Add(1, "mug", H(0.9f, 0.1f, 0));  // the single nearest view is a mug...
  m.Add(2, "box", H(0.8f, 0.2f, 0));  // ...but two of the three nearest are boxes
  m.Add(3, "box", H(0.75f, 0.25f, 0));
  m.Add(4, "can", H(0, 0, 1));
  const auto query = H(0.95f, 0.05f, 0);
  EXPECT_EQ(m.Classify(query, 3, 0, 1).category, "mug");
  const Classification voted = m.Classify(query, 3, 0, 3);
  EXPECT_EQ(voted.category, "box");
  EXPECT_EQ(voted.candidates[0].category, "box");
  EXPECT_EQ(voted.candidates[0].view_id, 2u);
  EXPECT_EQ(voted.confidence, 0.0f);  // the runner-up (mug) is nearer than the winner
  ASSERT_EQ(m.Nearest(query, 2).size(), 2u);
  EXPECT_EQ(m.Nearest(query, 2)[0].view_id, 1u);
}

TEST(InstanceMemory, LocalMeanPrefersTheCategoryWhoseOwnNearestViewsAreNearOnAverage) {
  // L2 from the origin: each view's distance is its first value.
  InstanceMemory m(3, DistanceKind::kL2);
  m.Add(1, "mug", H(0.01f, 0, 0));  // two very near mugs and two far ones...
  m.Add(2, "mug", H(0.02f, 0, 0));
  m.Add(3, "mug", H(0.99f, 0, 0));
  m.Add(8, "mug", H(0.999f, 0, 0));
  m.Add(4, "box", H(0.10f, 0, 0));  // ...four boxes, all fairly near
  m.Add(5, "box", H(0.11f, 0, 0));
  m.Add(6, "box", H(0.12f, 0, 0));
  m.Add(9, "box", H(0.13f, 0, 0));
  m.Add(7, "can", H(0.50f, 0, 0));  // a single can: its mean is its one view
  const auto query = H(0, 0, 0);
  EXPECT_EQ(m.Classify(query, 3, 0, 3, VoteRule::kMajority).category, "mug");  // 2 of 3 nearest
  const Classification lm = m.Classify(query, 3, 0, 3, VoteRule::kLocalMean);
  EXPECT_EQ(lm.category, "box");  // means of 3: box 0.11, mug 0.34, can 0.50
  ASSERT_EQ(lm.candidates.size(), 3u);
  EXPECT_EQ(lm.candidates[0].view_id, 4u);  // each candidate with its own nearest view
  EXPECT_EQ(lm.candidates[1].category, "mug");
  EXPECT_EQ(lm.candidates[2].category, "can");
  EXPECT_NEAR(lm.distance, 0.10f, 1e-6f);
  EXPECT_NEAR(lm.confidence, 1.0f - 0.11f / (1.02f / 3), 1e-5f);  // mug: 0.01, 0.02, 0.99
  // k = 1 is the nearest-view rule under either vote.
  EXPECT_EQ(m.Classify(query, 3, 0, 1, VoteRule::kLocalMean).category, "mug");
  // The unknown threshold reads the winner's nearest view, not its mean.
  EXPECT_TRUE(m.Classify(query, 3, 0.105f, 3, VoteRule::kLocalMean).known);
  EXPECT_FALSE(m.Classify(query, 3, 0.095f, 3, VoteRule::kLocalMean).known);
}

// With k or fewer views a category is scored by all but its farthest: three taught objects of
// which one is unlike the others do not make the category lose to one whose three are merely
// alike (the mean of all three ranked by the outlier).
TEST(InstanceMemory, LocalMeanOfAFewViewsLeavesTheFarthestOut) {
  InstanceMemory m(3, DistanceKind::kL2);
  m.Add(1, "mug", H(0.01f, 0, 0));
  m.Add(2, "mug", H(0.02f, 0, 0));
  m.Add(3, "mug", H(0.90f, 0, 0));
  m.Add(4, "box", H(0.10f, 0, 0));
  m.Add(5, "box", H(0.11f, 0, 0));
  m.Add(6, "box", H(0.12f, 0, 0));
  const Classification lm = m.Classify(H(0, 0, 0), 3, 0, 3, VoteRule::kLocalMean);
  EXPECT_EQ(lm.category, "mug");  // mug 0.015, box 0.105 (all three: mug 0.31, box 0.11)
  EXPECT_NEAR(lm.confidence, 1.0f - 0.015f / 0.105f, 1e-5f);
  // Two views: the nearest alone.
  InstanceMemory two(3, DistanceKind::kL2);
  two.Add(1, "mug", H(0.05f, 0, 0));
  two.Add(2, "mug", H(0.90f, 0, 0));
  two.Add(3, "box", H(0.10f, 0, 0));
  two.Add(4, "box", H(0.11f, 0, 0));
  EXPECT_EQ(two.Classify(H(0, 0, 0), 3, 0, 3, VoteRule::kLocalMean).category, "mug");
}

TEST(InstanceMemory, DistanceToAFewViewsCategoryLeavesTheFarthestOutAsTheVoteDoes) {
  InstanceMemory m(3, DistanceKind::kL2);
  m.Add(1, "mug", H(0.01f, 0, 0));
  m.Add(2, "mug", H(0.02f, 0, 0));
  m.Add(3, "mug", H(0.90f, 0, 0));
  // Three views, three neighbours asked: the two nearest, the number the local mean ranked by.
  EXPECT_NEAR(m.DistanceToCategory(H(0, 0, 0), "mug", 3), 0.015f, 1e-6f);
  m.Add(4, "mug", H(0.03f, 0, 0));
  // More views than neighbours: the three nearest.
  EXPECT_NEAR(m.DistanceToCategory(H(0, 0, 0), "mug", 3), 0.02f, 1e-6f);
  InstanceMemory one(3, DistanceKind::kL2);
  one.Add(1, "mug", H(0.5f, 0, 0));
  EXPECT_NEAR(one.DistanceToCategory(H(0, 0, 0), "mug", 3), 0.5f, 1e-6f);
  EXPECT_TRUE(std::isinf(one.DistanceToCategory(H(0, 0, 0), "box", 3)));
}

TEST(InstanceMemory, RejectsWrongDimensionAndDuplicateIds) {
  InstanceMemory m(3, DistanceKind::kChiSquared);
  EXPECT_THROW(m.Add(1, "mug", std::vector<float>{1, 0}), std::invalid_argument);
  m.Add(1, "mug", H(1, 0, 0));
  EXPECT_THROW(m.Add(1, "box", H(0, 1, 0)), std::invalid_argument);
}

// A memory large enough for the cluster index: `objects` objects of 3 categories, `views` noisy
// views each (multiplicative noise, as views of one object differ), 16 values per view.
struct ViewSet {
  std::vector<std::vector<float>> descriptors;
  std::vector<std::string> categories;
};
ViewSet ManyViews(std::size_t objects, std::size_t views, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> value(0.0f, 1.0f);
  std::normal_distribution<float> noise(0.0f, 0.15f);
  ViewSet out;
  std::vector<std::vector<float>> centres(objects, std::vector<float>(16));
  for (auto& c : centres) {
    for (float& v : c) v = value(rng);
  }
  for (std::size_t v = 0; v < views; ++v) {
    for (std::size_t o = 0; o < objects; ++o) {
      std::vector<float> d(16);
      for (std::size_t i = 0; i < 16; ++i) d[i] = centres[o][i] * std::exp(noise(rng));
      out.descriptors.push_back(std::move(d));
      out.categories.push_back("cat" + std::to_string(o % 3));
    }
  }
  return out;
}

void Fill(InstanceMemory& m, const ViewSet& set) {
  for (std::size_t i = 0; i < set.descriptors.size(); ++i) {
    m.Add(i + 1, set.categories[i], set.descriptors[i]);
  }
}

TEST(InstanceMemory, ClusterIndexOnlyForLargeMemoriesAndWhenAskedFor) {
  const ViewSet small = ManyViews(50, 100, 1);  // 5,000 views
  InstanceMemory m(16, DistanceKind::kChiSquared,
                   {.index = SearchIndex::kClusters, .index_probe = 4});
  Fill(m, small);
  EXPECT_FALSE(m.BuildIndex());
  EXPECT_EQ(m.index_lists(), 0u);
  const ViewSet large = ManyViews(250, 100, 2);  // 25,000 views
  InstanceMemory exact(16, DistanceKind::kChiSquared);
  Fill(exact, large);
  EXPECT_FALSE(exact.BuildIndex());  // SearchIndex::kExact
  InstanceMemory clustered(16, DistanceKind::kChiSquared, {.index = SearchIndex::kClusters});
  Fill(clustered, large);
  EXPECT_TRUE(clustered.BuildIndex());
  EXPECT_EQ(clustered.index_lists(), 128u);  // 2^round(log2(sqrt(25000)))
  EXPECT_EQ(clustered.descriptor_bytes_per_view(), 2 * exact.descriptor_bytes_per_view());
}

TEST(InstanceMemory, ClusterIndexAnswersLikeTheExactScan) {
  const ViewSet memory = ManyViews(250, 100, 3);
  // Queries: one more view of each stored object (same centres, fresh noise), and points far
  // from every object (other centres), where the index has no cluster to go by.
  ViewSet queries = ManyViews(250, 101, 3);
  queries.descriptors.erase(queries.descriptors.begin(), queries.descriptors.begin() + 25000);
  const ViewSet strangers = ManyViews(250, 1, 4);
  queries.descriptors.insert(queries.descriptors.end(), strangers.descriptors.begin(),
                             strangers.descriptors.end());
  InstanceMemory exact(16, DistanceKind::kChiSquared);
  Fill(exact, memory);
  // Probing every list compares every view: the very same answers.
  InstanceMemory all(16, DistanceKind::kChiSquared,
                     {.threads = 2, .index = SearchIndex::kClusters, .index_probe = 1u << 20});
  Fill(all, memory);
  ASSERT_TRUE(all.BuildIndex());
  // Probing 8 of 128 lists: the nearest view is found for nearly every query.
  InstanceMemory few(16, DistanceKind::kChiSquared,
                     {.index = SearchIndex::kClusters, .index_probe = 8});
  Fill(few, memory);
  ASSERT_TRUE(few.BuildIndex());
  std::size_t same_nearest = 0, same_nearest_stranger = 0;
  for (std::size_t i = 0; i < queries.descriptors.size(); ++i) {
    const auto& q = queries.descriptors[i];
    const Classification e = exact.Classify(q, 3, 0, 1);
    const Classification a = all.Classify(q, 3, 0, 1);
    EXPECT_EQ(a.category, e.category);
    EXPECT_FLOAT_EQ(a.distance, e.distance);
    EXPECT_FLOAT_EQ(a.confidence, e.confidence);
    ASSERT_EQ(a.candidates.size(), e.candidates.size());
    EXPECT_EQ(a.candidates[0].view_id, e.candidates[0].view_id);
    EXPECT_EQ(all.Classify(q, 3, 0, 5).category, exact.Classify(q, 3, 0, 5).category);
    EXPECT_EQ(all.Nearest(q, 4)[3].view_id, exact.Nearest(q, 4)[3].view_id);
    const bool found = few.Classify(q, 1, 0, 1).candidates[0].view_id == e.candidates[0].view_id;
    (i < 250 ? same_nearest : same_nearest_stranger) += found;
  }
  std::cout << "8 of " << few.index_lists() << " lists: nearest view found for " << same_nearest
            << " of 250 new views of stored objects, " << same_nearest_stranger
            << " of 250 points far from all\n";
  EXPECT_GE(same_nearest, 245u);           // measured: see the line above
  EXPECT_GE(same_nearest_stranger, 200u);  // no cluster to go by: a harder case
}

TEST(InstanceMemory, ClusterIndexFollowsTeachForgetRenameAndDelete) {
  const ViewSet memory = ManyViews(250, 90, 5);
  InstanceMemory exact(16, DistanceKind::kChiSquared);
  InstanceMemory indexed(16, DistanceKind::kChiSquared,
                         {.index = SearchIndex::kClusters, .index_probe = 1u << 20});
  Fill(exact, memory);
  Fill(indexed, memory);
  ASSERT_TRUE(indexed.BuildIndex());
  const ViewSet later = ManyViews(20, 30, 6);
  for (std::size_t i = 0; i < later.descriptors.size(); ++i) {
    exact.Add(100000 + i, "new", later.descriptors[i]);
    indexed.Add(100000 + i, "new", later.descriptors[i]);
  }
  for (std::uint64_t id = 1; id <= 22500; id += 7) {
    ASSERT_EQ(exact.RemoveView(id), indexed.RemoveView(id));
  }
  EXPECT_EQ(exact.RemoveCategory("cat1"), indexed.RemoveCategory("cat1"));
  EXPECT_EQ(exact.RenameCategory("cat2", "cat0"), indexed.RenameCategory("cat2", "cat0"));
  ASSERT_EQ(exact.num_views(), indexed.num_views());
  for (const auto& q : ManyViews(30, 1, 7).descriptors) {
    const Classification e = exact.Classify(q, 2, 0, 1);
    const Classification a = indexed.Classify(q, 2, 0, 1);
    EXPECT_EQ(a.category, e.category);
    EXPECT_FLOAT_EQ(a.distance, e.distance);
    EXPECT_EQ(a.candidates[0].view_id, e.candidates[0].view_id);
  }
}

// Stored frames (core/stored_frames.h): a view of several descriptors is as near as its nearest
// one and counts once, in the view counts and in every vote.
TEST(InstanceMemory, AViewsFramesCountOnceAndTheNearestFrameDecides) {
  InstanceMemory m(3, DistanceKind::kChiSquared, {}, 4);
  EXPECT_EQ(m.frames(), 4u);
  EXPECT_THROW(m.Add(1, "mug", H(1, 0, 0)), std::invalid_argument);  // one frame of four
  auto four = [](std::vector<float> a, std::vector<float> b, std::vector<float> c,
                 std::vector<float> d) {
    a.insert(a.end(), b.begin(), b.end());
    a.insert(a.end(), c.begin(), c.end());
    a.insert(a.end(), d.begin(), d.end());
    return a;
  };
  // The mug's view has all four frames close to the query; each box view has one.
  m.Add(1, "mug", four(H(1, 0.1f, 0), H(1, 0.12f, 0), H(1, 0.14f, 0), H(1, 0.16f, 0)));
  m.Add(2, "box", four(H(0, 0, 1), H(1, 0.2f, 0), H(0, 1, 1), H(0, 1, 0)));
  m.Add(3, "box", four(H(1, 0.25f, 0), H(0, 0, 1), H(0, 1, 1), H(0, 1, 0)));
  EXPECT_EQ(m.num_views(), 3u);
  EXPECT_EQ(m.CategoryViews("mug"), 1u);
  EXPECT_EQ(m.CategoryViews("box"), 2u);
  const std::vector<float> query = H(1, 0.1f, 0);
  const Classification nearest = m.Classify(query, 2, 0);
  EXPECT_EQ(nearest.category, "mug");
  EXPECT_FLOAT_EQ(nearest.distance, 0);
  EXPECT_EQ(nearest.candidates[1].view_id, 2u);  // its second frame
  const std::vector<float> box_frame = H(1, 0.2f, 0);
  EXPECT_FLOAT_EQ(nearest.candidates[1].distance,
                  ChiSquaredDistance(query.data(), box_frame.data(), 3));
  // Three nearest views: mug, box, box. Were frames views, the mug's four would take every vote.
  EXPECT_EQ(m.Classify(query, 2, 0, 3, VoteRule::kMajority).category, "box");
  const std::vector<Neighbour> three = m.Nearest(query, 3);
  ASSERT_EQ(three.size(), 3u);
  EXPECT_EQ(three[0].view_id, 1u);
  EXPECT_EQ(three[1].view_id, 2u);
  EXPECT_EQ(three[2].view_id, 3u);
  EXPECT_EQ(m.descriptor_bytes_per_view(),
            4 * InstanceMemory(3, DistanceKind::kChiSquared).descriptor_bytes_per_view());
}

// A memory of four frames per view answers like a one-frame memory holding every frame as a view
// of its own (id 4 x view + frame), through additions, removals, renames and the cluster index.
TEST(InstanceMemory, FramesAnswerLikeTheirFramesStoredAsViews) {
  const ViewSet set = ManyViews(250, 96, 8);  // 24,000 descriptors: 6,000 views of 4 frames
  InstanceMemory flat(16, DistanceKind::kChiSquared);
  InstanceMemory framed(16, DistanceKind::kChiSquared, {}, 4);
  InstanceMemory indexed(16, DistanceKind::kChiSquared,
                         {.index = SearchIndex::kClusters, .index_probe = 1u << 20}, 4);
  const std::size_t views = set.descriptors.size() / 4;
  for (std::size_t v = 0; v < views; ++v) {
    std::vector<float> all;
    for (std::size_t f = 0; f < 4; ++f) {
      const std::vector<float>& d = set.descriptors[4 * v + f];
      flat.Add(4 * v + f, set.categories[4 * v], d);
      all.insert(all.end(), d.begin(), d.end());
    }
    framed.Add(v, set.categories[4 * v], all);
    indexed.Add(v, set.categories[4 * v], all);
  }
  ASSERT_TRUE(indexed.BuildIndex());  // it files descriptors: 24,000 of them
  EXPECT_EQ(framed.num_views(), views);
  auto same = [&](const std::string& when) {
    ASSERT_EQ(flat.num_views(), 4 * framed.num_views()) << when;
    ASSERT_EQ(indexed.num_views(), framed.num_views()) << when;
    for (const auto& q : ManyViews(40, 1, 9).descriptors) {
      const Classification f = flat.Classify(q, 3, 0, 1);
      for (const InstanceMemory* m : {&framed, &indexed}) {
        const Classification c = m->Classify(q, 3, 0, 1);
        EXPECT_EQ(c.category, f.category) << when;
        EXPECT_FLOAT_EQ(c.distance, f.distance) << when;
        ASSERT_EQ(c.candidates.size(), f.candidates.size()) << when;
        for (std::size_t i = 0; i < c.candidates.size(); ++i) {
          EXPECT_EQ(c.candidates[i].view_id, f.candidates[i].view_id / 4) << when;
        }
        const std::vector<Neighbour> near = m->Nearest(q, 5);
        ASSERT_EQ(near.size(), 5u);
        std::vector<std::uint64_t> distinct;  // the flat memory's 5 nearest distinct views
        for (const Neighbour& n : flat.Nearest(q, 20)) {
          if (std::find(distinct.begin(), distinct.end(), n.view_id / 4) == distinct.end()) {
            distinct.push_back(n.view_id / 4);
          }
        }
        ASSERT_GE(distinct.size(), 5u);
        for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(near[i].view_id, distinct[i]) << when;
      }
    }
  };
  same("as filled");
  for (std::uint64_t v = 0; v < views; v += 7) {
    bool removed = framed.RemoveView(v);
    EXPECT_EQ(indexed.RemoveView(v), removed);
    for (std::uint64_t f = 0; f < 4; ++f) EXPECT_EQ(flat.RemoveView(4 * v + f), removed);
  }
  EXPECT_FALSE(framed.RemoveView(0));
  same("after removing every 7th view");
  const std::size_t removed = framed.RemoveCategory("cat1");
  EXPECT_EQ(indexed.RemoveCategory("cat1"), removed);
  EXPECT_EQ(flat.RemoveCategory("cat1"), 4 * removed);
  EXPECT_EQ(framed.CategoryViews("cat1"), 0u);
  const std::size_t moved = framed.RenameCategory("cat2", "cat0");
  EXPECT_EQ(indexed.RenameCategory("cat2", "cat0"), moved);
  EXPECT_EQ(flat.RenameCategory("cat2", "cat0"), 4 * moved);
  EXPECT_EQ(framed.CategoryViews("cat0"), framed.num_views());
  same("after forgetting cat1 and merging cat2 into cat0");
}

}  // namespace
}  // namespace orthonet
