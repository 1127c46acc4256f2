#include "orthonet/core/geometry/validation.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <sstream>

#include "orthonet/core/status_macros.h"

namespace orthonet {
namespace {

std::string Str(const Eigen::Vector3f& p) {
  std::ostringstream os;
  os << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return os.str();
}

}  // namespace

Status ValidateCloud(const PointCloud& cloud, const ValidationLimits& limits) {
  ORTHONET_RETURN_IF_ERROR(limits.Validate());
  const std::size_t n = cloud.size();
  if (n == 0) {
    return InvalidArgument(
        "cloud has no points; send the object's points in xyz or a PCD file in pcd");
  }
  if (n < limits.min_points) {
    return InvalidArgument("cloud has " + std::to_string(n) + " points; at least " +
                           std::to_string(limits.min_points) +
                           " are needed to compute the object's reference frame");
  }
  if (n > limits.max_points) {
    return InvalidArgument("cloud has " + std::to_string(n) + " points; at most " +
                           std::to_string(limits.max_points) +
                           " are accepted per view; downsample it (e.g. pcl::VoxelGrid)");
  }
  if (!cloud.rgb.empty() && cloud.rgb.size() != n) {
    return InvalidArgument("cloud has " + std::to_string(n) + " points but " +
                           std::to_string(cloud.rgb.size()) +
                           " colours; send 3 rgb bytes per point or none");
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    if (!p.allFinite()) {
      return InvalidArgument("point " + std::to_string(i) + " is not finite " + Str(p) +
                             "; remove NaN/Inf points first (e.g. pcl::removeNaNFromPointCloud)");
    }
    if (p.cwiseAbs().maxCoeff() > limits.max_abs_coordinate) {
      std::ostringstream os;
      os << "point " << i << " " << Str(p) << " lies beyond the accepted coordinate range +-"
         << limits.max_abs_coordinate << "; check the cloud's units";
      return InvalidArgument(os.str());
    }
  }

  // Spread: eigenvalues of the covariance, in double around the centroid.
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : cloud.points) c += p.cast<double>();
  c /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : cloud.points) {
    const Eigen::Vector3d d = p.cast<double>() - c;
    cov.noalias() += d * d.transpose();
  }
  cov /= static_cast<double>(n);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d ev = solver.eigenvalues().cwiseMax(0.0);  // ascending
  const double s1 = std::sqrt(ev(2)), s2 = std::sqrt(ev(1));
  const double scale = std::max(c.cwiseAbs().maxCoeff(), 1.0);
  if (!(s1 > 1e-9 * scale)) {
    return InvalidArgument("all " + std::to_string(n) +
                           " points are (nearly) identical; the object has no extent");
  }
  if (s2 < limits.min_relative_spread * s1) {
    return InvalidArgument(
        "cloud is collinear (its points lie on a line); a 3D object's reference "
        "frame needs spread in at least two more directions");
  }
  // A flat cloud (a billboard, a door, a sheet of paper) still has a frame: X and Y span the
  // plane, Z = X x Y is its normal. Only lines and points lack one.
  return Status::Ok();
}

Status ValidationLimits::Validate() const {
  if (min_points < 3) return InvalidArgument("min_points must be at least 3 (a frame needs 3)");
  if (min_points > max_points) {
    return InvalidArgument("min_points (" + std::to_string(min_points) + ") is above max_points (" +
                           std::to_string(max_points) + ")");
  }
  if (!(std::isfinite(max_abs_coordinate) && max_abs_coordinate > 0)) {
    return InvalidArgument("the largest coordinate accepted must be a number above 0");
  }
  if (!(std::isfinite(min_relative_spread) && min_relative_spread >= 0)) {
    return InvalidArgument("the smallest relative spread accepted must be a number >= 0");
  }
  return Status::Ok();
}

}  // namespace orthonet
