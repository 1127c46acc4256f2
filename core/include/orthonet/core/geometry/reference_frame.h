// The object reference frame of OrthographicNet (paper section III): origin at the centroid,
// X = first principal axis, Y = second, Z = X x Y; the signs of X and Y are fixed from the data so
// that the same object in any pose gets the same frame. This frame is the pose the daemon reports.
// Where the caller knows which way is up (a robot does: gravity, the table), an upright frame
// keeps Z along up and takes only X from the data, which a partial or noisy view cannot tip over.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "orthonet/core/geometry/cloud.h"
#include "orthonet/core/status.h"

namespace orthonet {

struct ReferenceFrame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();       // centroid, cloud frame
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();     // columns X, Y, Z in the cloud frame
  Eigen::Vector3d eigenvalues = Eigen::Vector3d::Zero();  // lambda1 >= lambda2 >= lambda3
  Eigen::Vector3d box_min = Eigen::Vector3d::Zero();      // tight box, object frame
  Eigen::Vector3d box_max = Eigen::Vector3d::Zero();
  // Z is the caller's up direction (ComputeUprightFrame), not the third principal axis: the
  // frame's only ambiguity is then a turn about Z.
  bool upright = false;

  Eigen::Vector3d size() const { return box_max - box_min; }
  // Side of the square projection planes: the largest box edge (scale invariance).
  double largest_edge() const { return size().maxCoeff(); }
  Eigen::Vector3d box_center_local() const { return 0.5 * (box_min + box_max); }
  Eigen::Vector3d box_center() const { return origin + axes * box_center_local(); }
  Eigen::Quaterniond orientation() const { return Eigen::Quaterniond(axes).normalized(); }
  // Object-frame coordinates of a cloud-frame point.
  Eigen::Vector3d ToLocal(const Eigen::Vector3f& p) const {
    return axes.transpose() * (p.cast<double>() - origin);
  }
};

// How the signs of X and Y are chosen.
enum class AxisSignRule {
  // orthonet's default: each axis from the Pearson correlation that flips with it (see
  // DisambiguateAxes); the frame does not depend on the eigen-solver's signs.
  kPearsonPerAxis,
  // The paper's text taken literally: s = r_x * r_y, axes (s v1, s v2, v1 x v2). The result still
  // depends on the solver's signs (s is unchanged when both v1 and v2 flip).
  kPaperProduct,
  // No disambiguation: the solver's signs (a baseline for the evaluation).
  kSolver,
};
const char* AxisSignRuleName(AxisSignRule rule);
StatusOr<AxisSignRule> ParseAxisSignRule(const std::string& name);

// Computes the frame of a validated cloud (see ValidateCloud). Fails with INVALID_ARGUMENT when the
// cloud has no 3D spread.
StatusOr<ReferenceFrame> ComputeReferenceFrame(const PointCloud& cloud,
                                               AxisSignRule rule = AxisSignRule::kPearsonPerAxis);

// The upright frame of a validated cloud: origin at the centroid, Z = `up` (any length, in the
// cloud's coordinates), X = the principal axis of the points projected across up, Y = Z x X. X's
// sign comes from the correlation of X with Z (the third moment along X when there is none), so
// that it does not depend on the solver either. `eigenvalues` holds the variances along X, Y, Z.
// Fails with INVALID_ARGUMENT when up is zero or the cloud has no spread across it (a vertical
// line).
StatusOr<ReferenceFrame> ComputeUprightFrame(const PointCloud& cloud, const Eigen::Vector3d& up);

// Which frame an object gets: the principal axes with `signs`, or, when `up` is set, the upright
// frame.
struct FrameOptions {
  AxisSignRule signs = AxisSignRule::kPearsonPerAxis;
  std::optional<Eigen::Vector3d> up;
  // Which side is above, for camera viewpoints: up, or the cloud frame's z without one.
  Eigen::Vector3d above() const { return up.value_or(Eigen::Vector3d::UnitZ()); }

  // OK when every field is in its range; else INVALID_ARGUMENT naming the setting (as orthonetd
  // calls it) and what it accepts.
  Status Validate() const;
};
StatusOr<ReferenceFrame> ComputeReferenceFrame(const PointCloud& cloud,
                                               const FrameOptions& options);

// "x,y,z" (three numbers, not all zero) or "none"; what ParseUpDirection reads back.
StatusOr<std::optional<Eigen::Vector3d>> ParseUpDirection(const std::string& text);
std::string UpDirectionText(const std::optional<Eigen::Vector3d>& up);

// The sign step alone, exposed for tests: given centred points and principal axes v1, v2 (any
// signs), returns the axes matrix [X Y Z] with X = +-v1, Y = +-v2, Z = X x Y. Pearson's correlation
// of the XoZ projection decides the sign of Y and that of YoZ the sign of X (each correlation flips
// with the other axis, see the .cpp); the result does not depend on the signs of v1 and v2.
Eigen::Matrix3d DisambiguateAxes(const std::vector<Eigen::Vector3d>& centred,
                                 const Eigen::Vector3d& v1, const Eigen::Vector3d& v2);

// All points in object-frame coordinates.
std::vector<Eigen::Vector3f> ToLocalPoints(const PointCloud& cloud, const ReferenceFrame& frame);

}  // namespace orthonet
