#include "orthonet/core/scenes/scene_segmentation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace orthonet {
namespace {

using ::testing::HasSubstr;

// A camera looking straight down at a table 1 m away (z forward: the table is z = 1, its normal
// towards the camera (0, 0, -1)), 0.8 x 0.6 m; on the table, boxes of given footprints and
// heights, seen from above (their tops). A 320 x 240 organized frame; the pixels beyond the table
// and at the image's corners have no depth (NaN).
struct Box {
  float x0, x1, y0, y1, height;
};

PointCloud TableScene(const std::vector<Box>& boxes, int width = 320, int height = 240) {
  PointCloud scene;
  scene.width = static_cast<std::uint32_t>(width);
  scene.height = static_cast<std::uint32_t>(height);
  const float f = 240, cx = width / 2.0f, cy = height / 2.0f;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      if ((u < 3 || u >= width - 3) && (v < 3 || v >= height - 3)) {
        scene.points.emplace_back(nan, nan, nan);
        continue;
      }
      const Eigen::Vector3f ray((u - cx) / f, (v - cy) / f, 1.0f);
      if (std::abs(ray.x()) > 0.4f || std::abs(ray.y()) > 0.3f) {  // cropped, as mOSD's frames are
        scene.points.emplace_back(nan, nan, nan);
        continue;
      }
      float z = 1.0f;
      for (const Box& b : boxes) {
        const float top = 1.0f - b.height;
        const Eigen::Vector3f p = ray * top;
        if (p.x() >= b.x0 && p.x() <= b.x1 && p.y() >= b.y0 && p.y() <= b.y1) z = std::min(z, top);
      }
      scene.points.push_back(ray * z);
    }
  }
  return scene;
}

const std::vector<Box> kTwoBoxes = {{-0.25f, -0.1f, -0.1f, 0.05f, 0.12f},
                                    {0.05f, 0.15f, 0.0f, 0.1f, 0.08f}};

TEST(SegmentScene, FindsTheTableAndEachObjectOnIt) {
  const PointCloud scene = TableScene(kTwoBoxes);
  StatusOr<SceneSegmentation> s = SegmentScene(scene, SceneOptions{});
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(s->organized);
  // The table's plane, its normal towards the camera at the origin.
  EXPECT_NEAR(s->plane.coefficients[2], -1.0f, 1e-3);
  EXPECT_NEAR(s->plane.coefficients[3], 1.0f, 1e-3);
  EXPECT_GT(s->plane.inliers, 1000u);
  ASSERT_EQ(s->objects.size(), 2u) << s->diagnosis;
  // Largest first; every point of an object is on its box's top, and indices are pixels.
  for (std::size_t k = 0; k < 2; ++k) {
    const Box& b = kTwoBoxes[k];
    const SceneObject& o = s->objects[k];
    ASSERT_EQ(o.indices.size(), o.cloud.size());
    for (std::size_t i = 0; i < o.cloud.size(); ++i) {
      EXPECT_EQ(o.cloud.points[i], scene.points[o.indices[i]]);
      EXPECT_NEAR(o.cloud.points[i].z(), 1.0f - b.height, 1e-5);
    }
  }
  EXPECT_TRUE(s->diagnosis.empty());
  EXPECT_GE(s->timings.total_ms(), 0.0);
}

TEST(SegmentScene, AnUnorganizedCloudGivesTheSameObjects) {
  PointCloud scene = TableScene(kTwoBoxes);
  PointCloud flat;
  for (const auto& p : scene.points) {
    if (p.allFinite()) flat.points.push_back(p);
  }
  std::mt19937 rng(3);
  std::shuffle(flat.points.begin(), flat.points.end(), rng);
  StatusOr<SceneSegmentation> organized = SegmentScene(scene, SceneOptions{});
  StatusOr<SceneSegmentation> s = SegmentScene(flat, SceneOptions{});
  ASSERT_TRUE(s.ok() && organized.ok());
  EXPECT_FALSE(s->organized);
  ASSERT_EQ(s->objects.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(s->objects[k].cloud.size(), organized->objects[k].cloud.size());
  }
}

TEST(SegmentScene, SizeFiltersAndMaxObjectsAreCounted) {
  const PointCloud scene = TableScene(kTwoBoxes);
  SceneOptions one;
  one.max_objects = 1;
  StatusOr<SceneSegmentation> s = SegmentScene(scene, one);
  ASSERT_TRUE(s.ok());
  ASSERT_EQ(s->objects.size(), 1u);
  EXPECT_EQ(s->beyond_max, 1u);
  SceneOptions big;
  big.min_object_size = 0.17f;  // the first box's diagonal is 0.21, the second's 0.14
  s = SegmentScene(scene, big);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->objects.size(), 1u);
  EXPECT_EQ(s->too_small, 1u);
}

TEST(SegmentScene, AGivenPlaneIsUsedAsItIs) {
  SceneOptions o;
  o.plane = Eigen::Vector4f(0, 0, -2, 2);  // z = 1, normal towards the camera, not unit length
  StatusOr<SceneSegmentation> s = SegmentScene(TableScene(kTwoBoxes), o);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(s->plane.given);
  EXPECT_NEAR(s->plane.coefficients[2], -1.0f, 1e-6);
  EXPECT_EQ(s->objects.size(), 2u);
}

TEST(SegmentScene, ARegionOfInterestLimitsTheSearch) {
  SceneOptions o;
  o.roi_min = Eigen::Vector3f(-0.4f, -0.3f, 0);
  o.roi_max = Eigen::Vector3f(0.0f, 0.3f, 3);  // the left half: the first box only
  StatusOr<SceneSegmentation> s = SegmentScene(TableScene(kTwoBoxes), o);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(s->objects.size(), 1u);
  EXPECT_LT(s->objects[0].cloud.points[0].x(), 0.0f);
}

TEST(SegmentScene, AnEmptyTableIsOkWithADiagnosis) {
  StatusOr<SceneSegmentation> s = SegmentScene(TableScene({}), SceneOptions{});
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(s->objects.empty());
  EXPECT_THAT(s->diagnosis, HasSubstr("table looks empty"));
  // Specks too small to be objects say so too.
  StatusOr<SceneSegmentation> specks =
      SegmentScene(TableScene({{0.0f, 0.01f, 0.0f, 0.01f, 0.05f}}), SceneOptions{});
  ASSERT_TRUE(specks.ok());
  EXPECT_TRUE(specks->objects.empty());
  EXPECT_THAT(specks->diagnosis, HasSubstr("too small"));
}

TEST(SegmentScene, BadScenesGetActionableErrors) {
  // Only NaNs.
  PointCloud nans;
  nans.width = 10;
  nans.height = 10;
  nans.points.assign(100, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  StatusOr<SceneSegmentation> s = SegmentScene(nans, SceneOptions{});
  EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.status().message(), HasSubstr("0 finite points"));
  // No plane: points scattered in a cube (a 2 cm slab holds about 100 of them).
  PointCloud cube;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  for (int i = 0; i < 5000; ++i) cube.points.emplace_back(u(rng), u(rng), 1.5f + u(rng));
  s = SegmentScene(cube, SceneOptions{});
  EXPECT_EQ(s.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(s.status().message(), HasSubstr("no support plane"));
  // Too many points.
  SceneOptions small;
  small.max_points = 1000;
  s = SegmentScene(TableScene(kTwoBoxes), small);
  EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.status().message(), HasSubstr("at most 1000"));
  // Options that contradict each other.
  SceneOptions heights;
  heights.min_height = 0.3f;
  heights.max_height = 0.2f;
  s = SegmentScene(TableScene(kTwoBoxes), heights);
  EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.status().message(), HasSubstr("scene_min_height < scene_max_height"));
}

}  // namespace
}  // namespace orthonet
