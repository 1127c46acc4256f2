// The inverted-file index: probing every list is the exact scan; on clustered data a few lists
// find the exact nearest view; its row bookkeeping follows the memory's swap-with-last removal.
#include "orthonet/core/memory/cluster_index.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace orthonet {
namespace {

constexpr std::size_t kDim = 32;

// `groups` random non-negative centres, `per_group` copies of each with multiplicative noise:
// the shape of a memory holding many views of a few objects.
std::vector<std::vector<float>> Clustered(std::size_t groups, std::size_t per_group,
                                          std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> centre(0.0f, 1.0f);
  std::normal_distribution<float> noise(0.0f, 0.2f);
  std::vector<std::vector<float>> centres(groups, std::vector<float>(kDim));
  for (auto& c : centres) {
    for (float& v : c) v = centre(rng) < 0.3f ? 0.0f : centre(rng);
  }
  std::vector<std::vector<float>> out;
  for (std::size_t i = 0; i < per_group; ++i) {
    for (const auto& c : centres) {
      std::vector<float> v(kDim);
      for (std::size_t d = 0; d < kDim; ++d) v[d] = c[d] * std::exp(noise(rng));
      out.push_back(std::move(v));
    }
  }
  return out;
}

DescriptorMatrix MatrixOf(const std::vector<std::vector<float>>& rows) {
  DescriptorMatrix m(kDim, DescriptorPrecision::kFloat32);
  for (const auto& r : rows) m.Append(r);
  return m;
}

IndexHit Exact(const DescriptorMatrix& m, std::span<const float> q) {
  std::vector<float> d(m.rows());
  m.Distances(DistanceKind::kChiSquared, q, 0, m.rows(), d.data());
  const auto best = std::min_element(d.begin(), d.end()) - d.begin();
  return {static_cast<std::uint32_t>(best), d[static_cast<std::size_t>(best)]};
}

TEST(ClusterIndex, ProbingEveryListIsTheExactScan) {
  const auto rows = Clustered(30, 20, 1);
  const DescriptorMatrix m = MatrixOf(rows);
  ClusterIndex index(kDim, DistanceKind::kChiSquared);
  index.Build(m, {.lists = 16, .threads = 2});
  EXPECT_EQ(index.lists(), 16u);
  EXPECT_EQ(index.rows(), rows.size());
  const auto queries = Clustered(30, 2, 2);  // other copies of other centres: never exact hits
  for (const auto& q : queries) {
    std::size_t scanned = 0;
    const auto hits = index.Search(q, 16, 3, &scanned);
    EXPECT_EQ(scanned, rows.size());
    ASSERT_EQ(hits.size(), 3u);
    const IndexHit exact = Exact(m, q);
    EXPECT_EQ(hits[0].row, exact.row);
    EXPECT_FLOAT_EQ(hits[0].distance, exact.distance);
    EXPECT_LE(hits[0].distance, hits[1].distance);
    EXPECT_LE(hits[1].distance, hits[2].distance);
  }
}

TEST(ClusterIndex, AFewListsFindTheNearestViewOnClusteredData) {
  // 40 objects x 50 views, one list per object's worth: queries are fresh views of the objects.
  const auto rows = Clustered(40, 50, 3);
  const DescriptorMatrix m = MatrixOf(rows);
  ClusterIndex index(kDim, DistanceKind::kChiSquared);
  index.Build(m, {.lists = 40, .threads = 2});
  std::mt19937 rng(4);
  const auto queries = Clustered(40, 50, 3);  // same centres (same seed), then re-noised
  std::size_t found = 0, scanned_total = 0, n = 0;
  std::normal_distribution<float> noise(0.0f, 0.2f);
  for (std::size_t i = 0; i < queries.size(); i += 10, ++n) {
    std::vector<float> q = queries[i];
    for (float& v : q) v *= std::exp(noise(rng));
    std::size_t scanned = 0;
    const auto hits = index.Search(q, 3, 1, &scanned);
    scanned_total += scanned;
    found += !hits.empty() && hits[0].distance <= Exact(m, q).distance;
  }
  const double recall = static_cast<double>(found) / static_cast<double>(n);
  const double share = static_cast<double>(scanned_total) / static_cast<double>(n * rows.size());
  std::cout << "3 of 40 lists: recall@1 " << recall << ", scanned " << share << " of the views\n";
  EXPECT_GE(recall, 0.95);  // measured 1.0
  EXPECT_LT(share, 0.2);    // ~3/40 of the views
}

TEST(ClusterIndex, FollowsAddsAndSwapWithLastRemovals) {
  auto rows = Clustered(10, 30, 5);
  DescriptorMatrix m = MatrixOf(rows);
  ClusterIndex index(kDim, DistanceKind::kChiSquared);
  index.Build(m, {.lists = 8, .threads = 1});
  std::mt19937 rng(6);
  const auto extra = Clustered(10, 10, 7);
  std::size_t next_extra = 0;
  for (int step = 0; step < 300; ++step) {
    if (step % 3 == 0 && next_extra < extra.size()) {
      index.Add(m.rows(), extra[next_extra]);
      m.Append(extra[next_extra++]);
    } else {
      const std::size_t row = std::uniform_int_distribution<std::size_t>(0, m.rows() - 1)(rng);
      index.RemoveBySwapWithLast(row);
      if (row != m.rows() - 1) m.CopyRow(m.rows() - 1, row);
      m.PopBack();
    }
    ASSERT_EQ(index.rows(), m.rows());
  }
  // Every row is filed once, under the right descriptor: probing all lists is the exact scan.
  for (const auto& q : Clustered(10, 3, 8)) {
    std::size_t scanned = 0;
    const auto hits = index.Search(q, index.lists(), 1, &scanned);
    EXPECT_EQ(scanned, m.rows());
    const IndexHit exact = Exact(m, q);
    ASSERT_EQ(hits.size(), 1u);
    EXPECT_EQ(hits[0].row, exact.row);
    EXPECT_FLOAT_EQ(hits[0].distance, exact.distance);
  }
}

TEST(ClusterIndex, FewerViewsThanListsGivesOneListPerView) {
  const auto rows = Clustered(3, 2, 9);
  ClusterIndex index(kDim, DistanceKind::kChiSquared);
  index.Build(MatrixOf(rows), {.lists = 100});
  EXPECT_EQ(index.lists(), rows.size());
  EXPECT_EQ(index.smallest_list(), 1u);
  EXPECT_EQ(index.largest_list(), 1u);
  const auto hits = index.Search(rows[4], 1, 1);
  ASSERT_EQ(hits.size(), 1u);
  EXPECT_EQ(hits[0].row, 4u);
  EXPECT_EQ(hits[0].distance, 0.0f);
}

}  // namespace
}  // namespace orthonet
