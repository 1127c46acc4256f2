// ThinCloud: the offline tool's --points, which measures how accuracy depends on cloud density.
#include <gtest/gtest.h>

#include "offline_evaluation.h"

namespace orthonet {
namespace {

PointCloud Numbered(std::size_t n, bool colours) {
  PointCloud cloud;
  cloud.frame_id = "object";
  for (std::size_t i = 0; i < n; ++i) {
    cloud.points.emplace_back(static_cast<float>(i), 0.0f, 0.0f);
    if (colours) cloud.rgb.push_back({static_cast<std::uint8_t>(i), 0, 0});
  }
  return cloud;
}

void ExpectSameCloud(const PointCloud& got, const PointCloud& want) {
  EXPECT_EQ(got.frame_id, want.frame_id);
  ASSERT_EQ(got.points.size(), want.points.size());
  ASSERT_EQ(got.rgb.size(), want.rgb.size());
  for (std::size_t i = 0; i < want.points.size(); ++i) {
    EXPECT_EQ(got.points[i], want.points[i]) << i;
  }
  for (std::size_t i = 0; i < want.rgb.size(); ++i) EXPECT_EQ(got.rgb[i], want.rgb[i]) << i;
}

TEST(ThinCloud, KeepsPointsSpreadEvenlyOverTheOrderWithTheirColours) {
  const PointCloud thin = ThinCloud(Numbered(10, /*colours=*/true), 4);
  ASSERT_EQ(thin.size(), 4u);
  ASSERT_EQ(thin.rgb.size(), 4u);
  EXPECT_EQ(thin.frame_id, "object");
  // Index i * 10 / 4: 0, 2, 5, 7.
  const float expected[] = {0, 2, 5, 7};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(thin.points[i].x(), expected[i]);
    EXPECT_EQ(thin.rgb[i][0], static_cast<std::uint8_t>(expected[i]));
  }
}

TEST(ThinCloud, TakesEveryOtherPointOfTheSharedCloudsWhenHalving) {
  const PointCloud thin = ThinCloud(Numbered(1024, /*colours=*/false), 512);
  ASSERT_EQ(thin.size(), 512u);
  EXPECT_TRUE(thin.rgb.empty());
  for (std::size_t i = 0; i < 512; ++i) EXPECT_EQ(thin.points[i].x(), static_cast<float>(2 * i));
}

TEST(ThinCloud, LeavesACloudOfAtMostTheCountAsItIs) {
  ExpectSameCloud(ThinCloud(Numbered(7, true), 7), Numbered(7, true));
  ExpectSameCloud(ThinCloud(Numbered(7, true), 100), Numbered(7, true));
}

TEST(ThinCloud, LeavesACloudWhoseColoursDoNotMatchItsPointsForValidationToRefuse) {
  PointCloud odd = Numbered(10, true);
  odd.rgb.pop_back();
  ExpectSameCloud(ThinCloud(odd, 4), odd);
  ExpectSameCloud(ThinCloud(Numbered(10, true), 0), Numbered(10, true));
}

}  // namespace
}  // namespace orthonet
