// Orthographic projections of simple synthetic shapes.
#include <gtest/gtest.h>

#include "orthonet/core/encoders/projection.h"
#include "orthonet/core/geometry/reference_frame.h"

namespace orthonet {
namespace {

// Points on a regular grid filling a box of half-extents (a, b, c), a > b > c (so X, Y, Z of the
// object frame are the box's x, y, z axes up to sign).
PointCloud SolidBox(float a, float b, float c, int n) {
  PointCloud cloud;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      for (int k = 0; k <= n; ++k) {
        cloud.points.emplace_back(a * (2.0f * i / n - 1), b * (2.0f * j / n - 1),
                                  c * (2.0f * k / n - 1));
      }
    }
  }
  return cloud;
}

struct Extent {
  float u0 = 1, u1 = 0, v0 = 1, v1 = 0;
};
Extent ExtentOf(const std::vector<ProjectedPoint>& pts) {
  Extent e;
  for (const auto& p : pts) {
    e.u0 = std::min(e.u0, p.u);
    e.u1 = std::max(e.u1, p.u);
    e.v0 = std::min(e.v0, p.v);
    e.v1 = std::max(e.v1, p.v);
  }
  return e;
}

TEST(Projection, BoxFillsThePlaneAlongItsLongestEdge) {
  const PointCloud box = SolidBox(4, 2, 1, 10);  // edges 8 x 4 x 2
  StatusOr<ReferenceFrame> f = ComputeReferenceFrame(box);
  ASSERT_TRUE(f.ok());
  const OrthographicViews views = ProjectOrthographic(ToLocalPoints(box, *f), *f);
  EXPECT_NEAR(views.side, 8.0, 1e-4);
  // Front (XoZ): u spans the whole plane (X = 8 units), v spans 2/8 of it, centred.
  const Extent front = ExtentOf(views[ViewPlane::kFront]);
  EXPECT_NEAR(front.u0, 0.0, 1e-5);
  EXPECT_NEAR(front.u1, 1.0, 1e-5);
  EXPECT_NEAR(front.v0, 0.5 - 0.125, 1e-5);
  EXPECT_NEAR(front.v1, 0.5 + 0.125, 1e-5);
  // Top (XoY): v spans 4/8.
  const Extent top = ExtentOf(views[ViewPlane::kTop]);
  EXPECT_NEAR(top.v0, 0.25, 1e-5);
  EXPECT_NEAR(top.v1, 0.75, 1e-5);
  // Right side (YoZ): u spans 4/8, v spans 2/8.
  const Extent side = ExtentOf(views[ViewPlane::kRightSide]);
  EXPECT_NEAR(side.u0, 0.25, 1e-5);
  EXPECT_NEAR(side.u1, 0.75, 1e-5);
  EXPECT_NEAR(side.v0, 0.375, 1e-5);
  EXPECT_NEAR(side.v1, 0.625, 1e-5);
}

TEST(Projection, DepthRunsFromTheNearFaceToTheFarFace) {
  const PointCloud box = SolidBox(4, 2, 1, 8);
  StatusOr<ReferenceFrame> f = ComputeReferenceFrame(box);
  ASSERT_TRUE(f.ok());
  const OrthographicViews views = ProjectOrthographic(ToLocalPoints(box, *f), *f);
  for (ViewPlane v : kAllViews) {
    float lo = 1, hi = 0;
    for (const auto& p : views[v]) {
      lo = std::min(lo, p.depth);
      hi = std::max(hi, p.depth);
    }
    EXPECT_NEAR(lo, 0.0, 1e-5) << ViewPlaneName(v);
    // Depth is measured in plane sides: the box is 4 (Y), 2 (Z), 8 (X) units deep in the views.
    const double expected = v == ViewPlane::kFront ? 0.5 : v == ViewPlane::kTop ? 0.25 : 1.0;
    EXPECT_NEAR(hi, expected, 1e-5) << ViewPlaneName(v);
  }
}

TEST(Projection, ScaleInvariant) {
  const PointCloud small = SolidBox(4, 2, 1, 6), big = SolidBox(40, 20, 10, 6);
  StatusOr<ReferenceFrame> fs = ComputeReferenceFrame(small), fb = ComputeReferenceFrame(big);
  ASSERT_TRUE(fs.ok() && fb.ok());
  const OrthographicViews a = ProjectOrthographic(ToLocalPoints(small, *fs), *fs);
  const OrthographicViews b = ProjectOrthographic(ToLocalPoints(big, *fb), *fb);
  for (ViewPlane v : kAllViews) {
    ASSERT_EQ(a[v].size(), b[v].size());
    for (std::size_t i = 0; i < a[v].size(); ++i) {
      EXPECT_NEAR(a[v][i].u, b[v][i].u, 1e-5);
      EXPECT_NEAR(a[v][i].v, b[v][i].v, 1e-5);
      EXPECT_NEAR(a[v][i].depth, b[v][i].depth, 1e-5);
    }
  }
}

TEST(Projection, ShadeIsTheNormalsCosineWithEachViewDirection) {
  const PointCloud box = SolidBox(4, 2, 1, 4);
  StatusOr<ReferenceFrame> f = ComputeReferenceFrame(box);
  ASSERT_TRUE(f.ok());
  const std::vector<Eigen::Vector3f> local = ToLocalPoints(box, *f);
  // Front looks along Y, top along Z, right-side along X; the sign of a normal does not matter.
  std::vector<Eigen::Vector3f> normals(local.size(), Eigen::Vector3f(0.6f, -0.8f, 0.0f));
  normals[0] = Eigen::Vector3f::Zero();  // a point without a normal
  const OrthographicViews views = ProjectOrthographic(local, *f, normals);
  const float expected[] = {0.8f, 0.0f, 0.6f};  // front, top, right-side
  for (ViewPlane v : kAllViews) {
    ASSERT_EQ(views[v].size(), local.size());
    EXPECT_EQ(views[v][0].shade, 1.0f) << ViewPlaneName(v) << ": drawn as if it faced the view";
    for (std::size_t i = 1; i < local.size(); ++i) {
      EXPECT_NEAR(views[v][i].shade, expected[static_cast<int>(v)], 1e-6) << ViewPlaneName(v);
    }
  }
  const OrthographicViews plain = ProjectOrthographic(local, *f);
  for (ViewPlane v : kAllViews) {  // without normals every point faces the observer
    for (const auto& p : plain[v]) EXPECT_EQ(p.shade, 1.0f);
  }
}

}  // namespace
}  // namespace orthonet
