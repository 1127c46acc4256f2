// Chi-squared distance (paper eq. 5) properties.
#include <gtest/gtest.h>

#include <random>

#include "orthonet/core/memory/distance.h"

namespace orthonet {
namespace {

std::vector<float> RandomHistogram(std::mt19937& rng, std::size_t n, double zero_fraction) {
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<float> h(n);
  float sum = 0;
  for (auto& v : h) {
    v = u(rng) < zero_fraction ? 0.0f : u(rng);
    sum += v;
  }
  for (auto& v : h) v /= sum;
  return h;
}

TEST(ChiSquared, KnownValue) {
  const float p[] = {0.5f, 0.5f, 0.0f}, q[] = {0.25f, 0.25f, 0.5f};
  // 1/2 * (0.0625/0.75 + 0.0625/0.75 + 0.25/0.5) = 1/2 * (1/6 + 0.5) = 1/3
  EXPECT_NEAR(ChiSquaredDistance(p, q, 3), 1.0 / 3.0, 1e-6);
}

TEST(ChiSquared, ZeroOnlyForIdenticalSymmetricAndBoundedForHistograms) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const auto p = RandomHistogram(rng, 75, 0.3), q = RandomHistogram(rng, 75, 0.3);
    const float d = ChiSquaredDistance(p.data(), q.data(), p.size());
    EXPECT_EQ(ChiSquaredDistance(p.data(), p.data(), p.size()), 0.0f);
    EXPECT_GT(d, 0.0f);
    EXPECT_FLOAT_EQ(d, ChiSquaredDistance(q.data(), p.data(), p.size()));
    EXPECT_LE(d, 1.0f + 1e-6f);  // for two histograms that each sum to 1
  }
}

TEST(ChiSquared, DisjointHistogramsAreAtMaximumDistance) {
  const float p[] = {1, 0, 0, 0}, q[] = {0, 0, 0.5f, 0.5f};
  EXPECT_NEAR(ChiSquaredDistance(p, q, 4), 1.0, 1e-6);
}

TEST(ChiSquared, EmptyBinsInBothContributeNothing) {
  const float p[] = {0, 0, 1}, q[] = {0, 0, 1};
  EXPECT_EQ(ChiSquaredDistance(p, q, 3), 0.0f);  // no 0/0 NaN
}

TEST(Distance, NamesRoundTrip) {
  for (DistanceKind k : {DistanceKind::kChiSquared, DistanceKind::kL2}) {
    EXPECT_EQ(ParseDistance(DistanceName(k)), k);
  }
  EXPECT_FALSE(ParseDistance("cosine-ish").has_value());
}

}  // namespace
}  // namespace orthonet
