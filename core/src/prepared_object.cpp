#include "orthonet/core/prepared_object.h"

namespace orthonet {

StatusOr<PreparedObject> PrepareObject(PointCloud cloud, const ValidationLimits& limits,
                                       AxisSignRule rule) {
  if (Status s = ValidateCloud(cloud, limits); !s.ok()) return s;
  StatusOr<ReferenceFrame> frame = ComputeReferenceFrame(cloud, rule);
  if (!frame.ok()) return frame.status();
  PreparedObject object;
  object.local = ToLocalPoints(cloud, *frame);
  object.frame = *frame;
  object.cloud = std::move(cloud);
  return object;
}

PreparedObject WithFlippedAxes(const PreparedObject& object, bool flip_x, bool flip_y,
                               bool mirror) {
  PreparedObject out;
  out.cloud = object.cloud;
  out.frame = object.frame;
  const double sx = flip_x ? -1 : 1, sy = flip_y ? -1 : 1, sz = sx * sy * (mirror ? -1 : 1);
  out.frame.axes.col(0) *= sx;
  out.frame.axes.col(1) *= sy;
  out.frame.axes.col(2) *= sz;
  const Eigen::Vector3d s(sx, sy, sz);
  const Eigen::Vector3d a = object.frame.box_min.cwiseProduct(s),
                        b = object.frame.box_max.cwiseProduct(s);
  out.frame.box_min = a.cwiseMin(b);
  out.frame.box_max = a.cwiseMax(b);
  out.local.reserve(object.local.size());
  const Eigen::Vector3f sf = s.cast<float>();
  for (const auto& p : object.local) out.local.push_back(p.cwiseProduct(sf));
  return out;
}

PreparedObject WithSwappedAxes(const PreparedObject& object) {
  PreparedObject out;
  out.cloud = object.cloud;
  out.frame = object.frame;
  out.frame.axes.col(0) = object.frame.axes.col(1);
  out.frame.axes.col(1) = object.frame.axes.col(0);
  out.frame.axes.col(2) = -object.frame.axes.col(2);
  std::swap(out.frame.eigenvalues.x(), out.frame.eigenvalues.y());  // each stays with its axis
  auto swap = [](const Eigen::Vector3d& v) { return Eigen::Vector3d(v.y(), v.x(), -v.z()); };
  const Eigen::Vector3d a = swap(object.frame.box_min), b = swap(object.frame.box_max);
  out.frame.box_min = a.cwiseMin(b);
  out.frame.box_max = a.cwiseMax(b);
  out.local.reserve(object.local.size());
  for (const auto& p : object.local) out.local.emplace_back(p.y(), p.x(), -p.z());
  return out;
}

}  // namespace orthonet
