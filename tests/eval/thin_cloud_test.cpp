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
  EXPECT_EQ(ThinCloud(Numbered(7, true), 7).size(), 7u);
  EXPECT_EQ(ThinCloud(Numbered(7, true), 100).size(), 7u);
}

}  // namespace
}  // namespace orthonet
