// Point normals from the spread of each point's neighbours (the shaded projection image).
#include <gtest/gtest.h>

#include <cmath>

#include "geometry/point_normals.h"

namespace orthonet {
namespace {

TEST(PointNormals, PointsOnATiltedPlaneGetThePlanesNormal) {
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 20; ++j) {
      const float x = 0.05f * i, y = 0.05f * j;
      points.emplace_back(x, y, 0.5f * x + 0.2f * y);
    }
  }
  const Eigen::Vector3f plane = Eigen::Vector3f(-0.5f, -0.2f, 1.0f).normalized();
  const std::vector<Eigen::Vector3f> normals = EstimateNormals(points, 16);
  ASSERT_EQ(normals.size(), points.size());
  for (const Eigen::Vector3f& n : normals) {
    EXPECT_NEAR(n.norm(), 1.0f, 1e-5f);
    EXPECT_GT(std::abs(n.dot(plane)), 0.9999f) << n.transpose();
  }
}

TEST(PointNormals, PointsOnALineOrOnOneSpotHaveNone) {
  std::vector<Eigen::Vector3f> line, spot(10, Eigen::Vector3f(1, 2, 3));
  for (int i = 0; i < 30; ++i) line.emplace_back(0.1f * i, 0.2f * i, -0.1f * i);
  for (const auto* points : {&line, &spot}) {
    for (const Eigen::Vector3f& n : EstimateNormals(*points, 16)) EXPECT_TRUE(n.isZero());
  }
}

TEST(PointNormals, FewerPointsThanNeighboursUseAllOfThem) {
  const std::vector<Eigen::Vector3f> square = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  for (const Eigen::Vector3f& n : EstimateNormals(square, 16)) {
    EXPECT_NEAR(std::abs(n.z()), 1.0f, 1e-6f);
  }
  EXPECT_TRUE(EstimateNormals({{0, 0, 0}, {1, 0, 0}}, 16)[0].isZero())
      << "two points span no plane";
  EXPECT_TRUE(EstimateNormals({}, 16).empty());
}

}  // namespace
}  // namespace orthonet
