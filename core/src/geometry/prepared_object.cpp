#include "orthonet/core/geometry/prepared_object.h"

#include "orthonet/core/status_macros.h"

namespace orthonet {

StatusOr<PreparedObject> PrepareObject(PointCloud cloud, const ValidationLimits& limits,
                                       const CleanupOptions& cleanup,
                                       const FrameOptions& frame_options) {
  ORTHONET_RETURN_IF_ERROR(cleanup.Validate());
  ORTHONET_RETURN_IF_ERROR(ValidateCloud(cloud, limits));
  // The cloud's own up (a robot's, per request) before the setting's (a daemon's frame_up).
  FrameOptions options = frame_options;
  if (cloud.up) options.up = cloud.up->cast<double>();
  PreparedObject object;
  if (cleanup.enabled()) {
    CleanupReport report;
    PointCloud cleaned = CleanObjectCloud(cloud, cleanup, limits.min_points, &report);
    if (cleaned.size() != cloud.size() || report.smoothed) {
      // What is left must still have a frame (a cleanup can leave a line of a sparse cloud).
      if (ValidateCloud(cleaned, limits).ok()) {
        object.received = std::make_shared<const PointCloud>(std::move(cloud));
        cloud = std::move(cleaned);
      }
    }
  }
  StatusOr<ReferenceFrame> frame = ComputeReferenceFrame(cloud, options);
  if (!frame.ok()) return frame.status();
  object.local = ToLocalPoints(cloud, *frame);
  object.frame = *frame;
  object.cloud = std::move(cloud);
  return object;
}

namespace {

// The same object in the frame whose local coordinates are m times the old ones, for a signed
// axis permutation m (sign flips, axis swaps): axes, eigenvalues, box and points move together.
PreparedObject WithAxesMapped(const PreparedObject& object, const Eigen::Matrix3d& m) {
  PreparedObject out;
  out.cloud = object.cloud;
  out.received = object.received;
  out.frame = object.frame;
  out.frame.axes = object.frame.axes * m.transpose();  // world = axes * p = axes * m^T * p'
  out.frame.eigenvalues = m.cwiseAbs() * object.frame.eigenvalues;  // each stays with its axis
  const Eigen::Vector3d a = m * object.frame.box_min, b = m * object.frame.box_max;
  out.frame.box_min = a.cwiseMin(b);
  out.frame.box_max = a.cwiseMax(b);
  const Eigen::Matrix3f mf = m.cast<float>();
  out.local.reserve(object.local.size());
  for (const auto& p : object.local) out.local.push_back(mf * p);
  return out;
}

}  // namespace

PreparedObject WithFlippedAxes(const PreparedObject& object, bool flip_x, bool flip_y,
                               bool mirror) {
  const double sx = flip_x ? -1 : 1, sy = flip_y ? -1 : 1, sz = sx * sy * (mirror ? -1 : 1);
  return WithAxesMapped(object, Eigen::Vector3d(sx, sy, sz).asDiagonal().toDenseMatrix());
}

PreparedObject WithSwappedAxes(const PreparedObject& object) {
  Eigen::Matrix3d m;
  m << 0, 1, 0,  // X' = Y
      1, 0, 0,   // Y' = X
      0, 0, -1;  // Z' = -Z keeps the frame right-handed
  return WithAxesMapped(object, m);
}

PreparedObject WithQuarterTurns(const PreparedObject& object, int quarters) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d quarter;
  quarter << 0, 1, 0,  // X' = Y
      -1, 0, 0,        // Y' = -X
      0, 0, 1;         // Z' = Z
  for (int i = 0; i < ((quarters % 4) + 4) % 4; ++i) m = quarter * m;
  return WithAxesMapped(object, m);
}

}  // namespace orthonet
