// Bad clouds are rejected with messages a person can act on; real clouds pass.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/geometry/validation.h"
#include "shared_data.h"

namespace orthonet {
namespace {

using ::testing::HasSubstr;

PointCloud Chair() {
  StatusOr<PointCloud> c = LoadPcdFile(testing::ModelNetPath("chair/test/chair_0890.pcd"));
  EXPECT_TRUE(c.ok());
  return c.ok() ? std::move(c).value() : PointCloud{};
}

void ExpectRejected(const PointCloud& cloud, const std::string& fragment,
                    const ValidationLimits& limits = {}) {
  const Status s = ValidateCloud(cloud, limits);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
  EXPECT_THAT(s.message(), HasSubstr(fragment));
}

TEST(Validation, AcceptsARealCloud) { EXPECT_TRUE(ValidateCloud(Chair(), {}).ok()); }

TEST(Validation, RejectsEmpty) { ExpectRejected({}, "no points"); }

TEST(Validation, RejectsTooFewPoints) {
  PointCloud c;
  c.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  ExpectRejected(c, "at least 16");
}

TEST(Validation, RejectsTooManyPoints) {
  ValidationLimits limits;
  limits.max_points = 100;
  ExpectRejected(Chair(), "at most 100", limits);
}

TEST(Validation, RejectsNaNAndInfWithThePointIndex) {
  PointCloud c = Chair();
  c.points[17].y() = std::numeric_limits<float>::quiet_NaN();
  ExpectRejected(c, "point 17 is not finite");
  c = Chair();
  c.points[3].x() = std::numeric_limits<float>::infinity();
  ExpectRejected(c, "point 3 is not finite");
}

TEST(Validation, RejectsHugeCoordinates) {
  PointCloud c = Chair();
  c.points[5].z() = 1e30f;
  ExpectRejected(c, "coordinate range");
}

TEST(Validation, RejectsIdenticalPoints) {
  PointCloud c;
  c.points.assign(100, Eigen::Vector3f(1.5f, -2.0f, 3.0f));
  ExpectRejected(c, "identical");
}

TEST(Validation, RejectsCollinear) {
  PointCloud c;
  for (int i = 0; i < 100; ++i) c.points.emplace_back(i * 0.1f, i * 0.2f, i * 0.3f);
  ExpectRejected(c, "collinear");
}

// ModelNet40 has exactly flat models (billboard people and plants, doors): the frame is defined.
TEST(Validation, AcceptsPlanar) {
  PointCloud c;
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 20; ++j) c.points.emplace_back(i * 0.1f, j * 0.05f, 2.0f);
  }
  EXPECT_TRUE(ValidateCloud(c, ValidationLimits{}).ok());
}

TEST(Validation, RejectsColourCountMismatch) {
  PointCloud c = Chair();
  c.rgb.resize(10);
  ExpectRejected(c, "colours");
}

}  // namespace
}  // namespace orthonet
