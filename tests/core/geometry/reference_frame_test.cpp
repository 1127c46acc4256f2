// The paper's object reference frame on real ModelNet10 clouds: it follows rigid motions and
// scalings of the object, and its sign step does not depend on the eigen-solver's signs. The
// upright frame (with the caller's up) below.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>

#include "modelnet_pcd.h"
#include "orthonet/core/geometry/prepared_object.h"
#include "orthonet/core/geometry/reference_frame.h"
#include "orthonet/core/geometry/stored_frames.h"
#include "orthonet/core/geometry/visible_points.h"
#include "transforms.h"

namespace orthonet {
namespace {

class FrameOnRealClouds : public ::testing::TestWithParam<const char*> {};

TEST_P(FrameOnRealClouds, IsRightHandedAndOrthonormal) {
  const PointCloud cloud = testing::LoadModelNetPcd(GetParam());
  StatusOr<ReferenceFrame> f = ComputeReferenceFrame(cloud);
  ASSERT_TRUE(f.ok());
  EXPECT_TRUE((f->axes.transpose() * f->axes).isIdentity(1e-9));
  EXPECT_NEAR(f->axes.determinant(), 1.0, 1e-9);
  EXPECT_GE(f->eigenvalues(0), f->eigenvalues(1));
  EXPECT_GE(f->eigenvalues(1), f->eigenvalues(2));
}

TEST_P(FrameOnRealClouds, FollowsRotationTranslationAndScale) {
  const PointCloud cloud = testing::LoadModelNetPcd(GetParam());
  StatusOr<ReferenceFrame> base = ComputeReferenceFrame(cloud);
  ASSERT_TRUE(base.ok());
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> scale(0.25, 4.0), shift(-100, 100);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d r = testing::RandomRotation(rng);
    const Eigen::Vector3d t(shift(rng), shift(rng), shift(rng));
    const double s = scale(rng);
    StatusOr<ReferenceFrame> moved = ComputeReferenceFrame(testing::Transform(cloud, r, t, s));
    ASSERT_TRUE(moved.ok());
    const double size = base->largest_edge();
    // The pose follows the transform: origin, axes and box size.
    EXPECT_LT((moved->origin - (s * r * base->origin + t)).norm(), 1e-4 * s * size) << trial;
    EXPECT_TRUE(moved->axes.isApprox(r * base->axes, 1e-4)) << "trial " << trial << "\n"
                                                            << moved->axes << "\nvs\n"
                                                            << r * base->axes;
    EXPECT_LT((moved->size() - s * base->size()).norm(), 1e-4 * s * size) << trial;
  }
}

INSTANTIATE_TEST_SUITE_P(ModelNet10, FrameOnRealClouds,
                         ::testing::Values("chair/test/chair_0890.pcd", "table/test/table_0393.pcd",
                                           "bathtub/test/bathtub_0107.pcd",
                                           "monitor/test/monitor_0466.pcd",
                                           "toilet/test/toilet_0345.pcd"));

TEST(SignDisambiguation, SameAxesWhateverSignsTheSolverReturns) {
  const PointCloud cloud = testing::LoadModelNetPcd("chair/test/chair_0890.pcd");
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : cloud.points) c += p.cast<double>();
  c /= static_cast<double>(cloud.size());
  std::vector<Eigen::Vector3d> centred;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : cloud.points) {
    centred.push_back(p.cast<double>() - c);
    cov += centred.back() * centred.back().transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  const Eigen::Vector3d v1 = es.eigenvectors().col(2), v2 = es.eigenvectors().col(1);
  const Eigen::Matrix3d reference = DisambiguateAxes(centred, v1, v2);
  for (double a : {1.0, -1.0}) {
    for (double b : {1.0, -1.0}) {
      EXPECT_TRUE(DisambiguateAxes(centred, a * v1, b * v2).isApprox(reference, 1e-12))
          << "signs " << a << " " << b;
    }
  }
  // And the result is one of the four candidate frames, right-handed.
  EXPECT_NEAR(std::abs(reference.col(0).dot(v1)), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(reference.col(1).dot(v2)), 1.0, 1e-12);
  EXPECT_NEAR(reference.determinant(), 1.0, 1e-12);
}

TEST(SignDisambiguation, MirroredObjectGetsMirroredAxes) {
  // An asymmetric synthetic object: an L of points. Its frame must make the long leg point the
  // same way whichever way round it is sent.
  PointCloud l;
  for (int i = 0; i < 200; ++i) l.points.emplace_back(i * 0.01f, 0.0f, (i % 7) * 0.001f);
  for (int i = 1; i < 60; ++i) l.points.emplace_back(0.0f, i * 0.01f, (i % 5) * 0.001f);
  StatusOr<ReferenceFrame> a = ComputeReferenceFrame(l);
  const Eigen::Matrix3d flip = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  StatusOr<ReferenceFrame> b =
      ComputeReferenceFrame(testing::Transform(l, flip, Eigen::Vector3d::Zero(), 1.0));
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE(b->axes.isApprox(flip * a->axes, 1e-6));
}

TEST(SignRules, EveryRuleGivesARightHandedFrameOnThePrincipalAxes) {
  const PointCloud cloud = testing::LoadModelNetPcd("toilet/test/toilet_0345.pcd");
  StatusOr<ReferenceFrame> ref = ComputeReferenceFrame(cloud);
  ASSERT_TRUE(ref.ok());
  for (AxisSignRule rule :
       {AxisSignRule::kPearsonPerAxis, AxisSignRule::kPaperProduct, AxisSignRule::kSolver}) {
    StatusOr<ReferenceFrame> f = ComputeReferenceFrame(cloud, rule);
    ASSERT_TRUE(f.ok()) << AxisSignRuleName(rule);
    EXPECT_NEAR(f->axes.determinant(), 1.0, 1e-9) << AxisSignRuleName(rule);
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(std::abs(f->axes.col(a).dot(ref->axes.col(a))), 1.0, 1e-9)
          << AxisSignRuleName(rule);
    }
    EXPECT_EQ(ParseAxisSignRule(AxisSignRuleName(rule)).value(), rule);
  }
}

TEST(SignRules, FlippedFramesStayConsistentWithTheirPoints) {
  StatusOr<PreparedObject> o =
      PrepareObject(testing::LoadModelNetPcd("chair/test/chair_0890.pcd"), ValidationLimits{});
  ASSERT_TRUE(o.ok());
  // Variants 4-7 are the mirror images (Z negated as well): left-handed frames.
  for (int variant = 1; variant < 8; ++variant) {
    const PreparedObject f = WithFlippedAxes(*o, variant & 1, variant & 2, variant & 4);
    EXPECT_NEAR(f.frame.axes.determinant(), variant & 4 ? -1.0 : 1.0, 1e-9);
    EXPECT_TRUE(f.frame.size().isApprox(o->frame.size(), 1e-9));
    for (std::size_t i = 0; i < f.local.size(); i += 97) {
      EXPECT_LT((f.frame.ToLocal(f.cloud.points[i]).cast<float>() - f.local[i]).norm(), 1e-3f);
      EXPECT_TRUE((f.local[i].array() >= f.frame.box_min.cast<float>().array() - 1e-3f).all());
    }
  }
}

TEST(SignRules, SwappedFramesStayRightHandedAndConsistentWithTheirPoints) {
  StatusOr<PreparedObject> o =
      PrepareObject(testing::LoadModelNetPcd("chair/test/chair_0890.pcd"), ValidationLimits{});
  ASSERT_TRUE(o.ok());
  const PreparedObject s = WithSwappedAxes(*o);
  EXPECT_NEAR(s.frame.axes.determinant(), 1.0, 1e-9);
  EXPECT_TRUE(s.frame.axes.col(0).isApprox(o->frame.axes.col(1), 1e-12));
  EXPECT_TRUE(s.frame.axes.col(1).isApprox(o->frame.axes.col(0), 1e-12));
  EXPECT_DOUBLE_EQ(s.frame.eigenvalues.x(), o->frame.eigenvalues.y());
  EXPECT_NEAR(s.frame.size().x(), o->frame.size().y(), 1e-9);
  EXPECT_NEAR(s.frame.size().z(), o->frame.size().z(), 1e-9);
  EXPECT_NEAR(s.frame.largest_edge(), o->frame.largest_edge(), 1e-9);
  for (std::size_t i = 0; i < s.local.size(); i += 97) {
    EXPECT_LT((s.frame.ToLocal(s.cloud.points[i]).cast<float>() - s.local[i]).norm(), 1e-3f);
    EXPECT_TRUE((s.local[i].array() >= s.frame.box_min.cast<float>().array() - 1e-3f).all());
    EXPECT_TRUE((s.local[i].array() <= s.frame.box_max.cast<float>().array() + 1e-3f).all());
  }
  // The points are moved exactly (a signed permutation, no rounding): the rendered images, and so
  // the stored features, do not depend on how the mapping is computed.
  const PreparedObject f = WithFlippedAxes(*o, true, false);
  for (std::size_t i = 0; i < s.local.size(); ++i) {
    const Eigen::Vector3f& p = o->local[i];
    ASSERT_EQ(s.local[i], Eigen::Vector3f(p.y(), p.x(), -p.z())) << i;
    ASSERT_EQ(f.local[i], Eigen::Vector3f(-p.x(), p.y(), -p.z())) << i;
  }
}

// The upright frame: Z along the caller's up, X the principal axis across it. It follows turns
// about up and any change of coordinates that carries up along, keeps its Z where a partial view
// tips the principal axes, and is stored under its quarter turns about up.

const Eigen::Vector3d kUp(0, 0, 1);  // ModelNet10's models stand on z

class UprightFrameOnRealClouds : public ::testing::TestWithParam<const char*> {};

TEST_P(UprightFrameOnRealClouds, IsRightHandedWithZAlongUp) {
  StatusOr<ReferenceFrame> f = ComputeUprightFrame(testing::LoadModelNetPcd(GetParam()), 3.0 * kUp);
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  EXPECT_TRUE(f->upright);
  EXPECT_TRUE((f->axes.transpose() * f->axes).isIdentity(1e-9));
  EXPECT_NEAR(f->axes.determinant(), 1.0, 1e-9);
  EXPECT_TRUE(f->axes.col(2).isApprox(kUp, 1e-12));
  EXPECT_GE(f->eigenvalues(0), f->eigenvalues(1));  // X carries the larger spread across up
}

TEST_P(UprightFrameOnRealClouds, FollowsTurnsAboutUpTranslationAndScale) {
  const PointCloud cloud = testing::LoadModelNetPcd(GetParam());
  StatusOr<ReferenceFrame> base = ComputeUprightFrame(cloud, kUp);
  ASSERT_TRUE(base.ok());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi),
      scale(0.25, 4.0), shift(-100, 100);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d r = Eigen::AngleAxisd(angle(rng), kUp).toRotationMatrix();
    const Eigen::Vector3d t(shift(rng), shift(rng), shift(rng));
    const double s = scale(rng);
    StatusOr<ReferenceFrame> moved = ComputeUprightFrame(testing::Transform(cloud, r, t, s), kUp);
    ASSERT_TRUE(moved.ok());
    const double size = base->largest_edge();
    EXPECT_LT((moved->origin - (s * r * base->origin + t)).norm(), 1e-4 * s * size) << trial;
    EXPECT_TRUE(moved->axes.isApprox(r * base->axes, 1e-4)) << trial;
    EXPECT_LT((moved->size() - s * base->size()).norm(), 1e-4 * s * size) << trial;
  }
}

// A robot sends clouds in its camera's frame, where up is some other vector: the same object
// with up carried along gets the same object-frame points.
TEST_P(UprightFrameOnRealClouds, AnyCoordinatesWithTheirUpGiveTheSameLocalPoints) {
  const PointCloud cloud = testing::LoadModelNetPcd(GetParam());
  StatusOr<PreparedObject> base = PrepareObject(cloud, ValidationLimits{}, {}, {.up = kUp});
  ASSERT_TRUE(base.ok());
  std::mt19937 rng(11);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Matrix3d r = testing::RandomRotation(rng);
    StatusOr<PreparedObject> moved = PrepareObject(testing::Transform(cloud, r, {1, 2, 3}, 1.0),
                                                   ValidationLimits{}, {}, {.up = r * kUp});
    ASSERT_TRUE(moved.ok());
    const float tolerance = 1e-4f * static_cast<float>(base->frame.largest_edge());
    for (std::size_t i = 0; i < base->local.size(); i += 97) {
      EXPECT_LT((moved->local[i] - base->local[i]).norm(), tolerance) << trial << " point " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(ModelNet10, UprightFrameOnRealClouds,
                         ::testing::Values("chair/test/chair_0890.pcd", "table/test/table_0393.pcd",
                                           "bathtub/test/bathtub_0107.pcd",
                                           "monitor/test/monitor_0466.pcd",
                                           "toilet/test/toilet_0345.pcd"));

// The rotation between a view's frame and the nearest of the frames its complete object is stored
// under (FramesToStore: the sign flips, or an upright frame's quarter turns), in degrees.
double DegreesToNearestStoredFrame(const PreparedObject& complete, const ReferenceFrame& view) {
  double best = 180;
  for (const PreparedObject& f : FramesToStore(complete, StoredFrames::kAllSigns)) {
    const double c = ((f.frame.axes.transpose() * view.axes).trace() - 1) / 2;
    best = std::min(best, std::acos(std::clamp(c, -1.0, 1.0)) * 180 / std::numbers::pi);
  }
  return best;
}

// What a camera sees of a chair from above and to one side: its principal axes lean with the
// missing half, while the upright frame keeps Z up, and over the views it stays nearer the frames
// the complete chair is stored under.
TEST(UprightFrame, APartialViewStaysNearerTheCompleteObjectsFramesThanThePrincipalAxes) {
  const PointCloud chair = testing::LoadModelNetPcd("chair/train/chair_0001.pcd");
  StatusOr<PreparedObject> principal_whole = PrepareObject(chair, ValidationLimits{});
  StatusOr<PreparedObject> upright_whole =
      PrepareObject(chair, ValidationLimits{}, {}, {.up = kUp});
  ASSERT_TRUE(principal_whole.ok() && upright_whole.ok());
  double worst_tilt = 0, principal_off = 0, upright_off = 0;
  const std::vector<Eigen::Vector3d> eyes = HemisphereViewpoints(chair, 8);
  for (const Eigen::Vector3d& eye : eyes) {
    const PointCloud seen = VisiblePart(chair, eye);
    StatusOr<ReferenceFrame> principal = ComputeReferenceFrame(seen);
    StatusOr<ReferenceFrame> upright = ComputeUprightFrame(seen, kUp);
    ASSERT_TRUE(principal.ok() && upright.ok());
    EXPECT_TRUE(upright->axes.col(2).isApprox(kUp, 1e-12));
    EXPECT_NEAR(upright->axes.col(0).dot(kUp), 0.0, 1e-12);
    // How far the principal frame's nearest axis to up leans away from it.
    const double best = (principal->axes.transpose() * kUp).cwiseAbs().maxCoeff();
    worst_tilt = std::max(worst_tilt, std::acos(std::min(1.0, best)) * 180 / std::numbers::pi);
    principal_off += DegreesToNearestStoredFrame(*principal_whole, *principal) / eyes.size();
    upright_off += DegreesToNearestStoredFrame(*upright_whole, *upright) / eyes.size();
  }
  EXPECT_GT(worst_tilt, 10.0) << "no view tipped the principal axes: the test shows nothing";
  EXPECT_LT(upright_off, principal_off) << "mean degrees to the nearest stored frame";
  std::cout << "mean degrees from a view's frame to the nearest stored frame: principal axes "
            << principal_off << ", upright " << upright_off << "\n";
}

TEST(UprightFrame, RefusesAZeroUpAndAVerticalLineButTakesAFlatObject) {
  PointCloud line;
  for (int i = 0; i < 10; ++i) line.points.emplace_back(0.f, 0.f, static_cast<float>(i));
  StatusOr<ReferenceFrame> f = ComputeUprightFrame(line, kUp);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(f.status().message().find("no spread across the up direction"), std::string::npos);
  // The same line along a tilted up: across it only rounding is left.
  const Eigen::Vector3d tilted = Eigen::Vector3d(1, 2, 3).normalized();
  PointCloud slanted;
  for (int i = 0; i < 10; ++i) slanted.points.push_back((0.7 * i * tilted).cast<float>());
  EXPECT_FALSE(ComputeUprightFrame(slanted, tilted).ok());

  PointCloud flat;  // a square lying on the table: no height at all
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 5; ++j) flat.points.emplace_back(0.1f * i, 0.1f * j, 0.f);
  }
  StatusOr<ReferenceFrame> lying = ComputeUprightFrame(flat, kUp);
  ASSERT_TRUE(lying.ok()) << lying.status().ToString();
  EXPECT_NEAR(std::abs(lying->axes.col(0).x()), 1.0, 1e-9);  // along the longer side
  EXPECT_FALSE(ComputeUprightFrame(flat, Eigen::Vector3d::Zero()).ok());
  EXPECT_FALSE(ComputeUprightFrame(flat, Eigen::Vector3d(0, 0, std::nan(""))).ok());
}

TEST(UprightFrame, UpDirectionsParseAndPrint) {
  StatusOr<std::optional<Eigen::Vector3d>> up = ParseUpDirection("0,-1,0");
  ASSERT_TRUE(up.ok());
  ASSERT_TRUE(up->has_value());
  EXPECT_EQ(**up, Eigen::Vector3d(0, -1, 0));
  EXPECT_EQ(UpDirectionText(*up), "0,-1,0");
  StatusOr<std::optional<Eigen::Vector3d>> none = ParseUpDirection("none");
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
  EXPECT_EQ(UpDirectionText(std::nullopt), "none");
  for (const char* bad : {"0,0,0", "1,2", "1,2,3,4", "x,y,z", "1;2;3", "0,0,inf"}) {
    StatusOr<std::optional<Eigen::Vector3d>> r = ParseUpDirection(bad);
    EXPECT_FALSE(r.ok()) << bad;
    if (!r.ok()) {
      EXPECT_NE(r.status().message().find("x,y,z"), std::string::npos) << bad;
    }
  }
}

TEST(UprightFrame, IsStoredUnderItsQuarterTurnsAboutUpAndNamedInTheFingerprint) {
  StatusOr<PreparedObject> object = PrepareObject(
      testing::LoadModelNetPcd("chair/test/chair_0890.pcd"), ValidationLimits{}, {}, {.up = kUp});
  ASSERT_TRUE(object.ok());
  const std::vector<PreparedObject> frames = FramesToStore(*object, StoredFrames::kAllSigns);
  ASSERT_EQ(frames.size(), 4u);
  for (std::size_t q = 0; q < 4; ++q) {
    const ReferenceFrame& f = frames[q].frame;
    EXPECT_NEAR(f.axes.determinant(), 1.0, 1e-9) << q;
    EXPECT_TRUE(f.axes.col(2).isApprox(kUp, 1e-12)) << q << ": never upside down";
    const double turn = std::atan2(f.axes.col(0).dot(object->frame.axes.col(1)),
                                   f.axes.col(0).dot(object->frame.axes.col(0)));
    EXPECT_NEAR(std::remainder(turn - q * std::numbers::pi / 2, 2 * std::numbers::pi), 0, 1e-9)
        << q;
    // The same points, seen from the turned axes.
    for (std::size_t i = 0; i < object->local.size(); i += 101) {
      const Eigen::Vector3d world = f.origin + f.axes * frames[q].local[i].cast<double>();
      EXPECT_LT((world - object->cloud.points[i].cast<double>()).norm(), 1e-4 * f.largest_edge());
    }
  }
  EXPECT_EQ(MemoryFingerprint("cnn/v1/x", StoredFrames::kAllSigns, {}, {.up = kUp}),
            "cnn/v1/x/frames=all-signs/upright");
  EXPECT_EQ(MemoryFingerprint("cnn/v1/x", StoredFrames::kObject, {}, {.up = -kUp}),
            "cnn/v1/x/upright");
}

TEST(UprightFrame, CameraViewpointsLieOnTheSideOfUp) {
  const PointCloud chair = testing::LoadModelNetPcd("chair/train/chair_0001.pcd");
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : chair.points) c += p.cast<double>();
  c /= static_cast<double>(chair.size());
  const Eigen::Vector3d up(0, -1, 0);
  const std::vector<Eigen::Vector3d> eyes = HemisphereViewpoints(chair, 16, 3.0, up);
  ASSERT_EQ(eyes.size(), 16u);
  for (const Eigen::Vector3d& eye : eyes) EXPECT_GT((eye - c).dot(up), 0.0);
}

}  // namespace
}  // namespace orthonet
