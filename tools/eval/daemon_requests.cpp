#include "daemon_requests.h"

#include <cstring>
#include <limits>

namespace orthonet {

v1::PointCloud CloudToProto(const PointCloud& cloud, const std::optional<Eigen::Vector3d>& up) {
  v1::PointCloud out;
  out.mutable_xyz()->Reserve(static_cast<int>(cloud.size() * 3));
  for (const auto& p : cloud.points) {
    out.add_xyz(p.x());
    out.add_xyz(p.y());
    out.add_xyz(p.z());
  }
  if (up) {
    out.mutable_up()->set_x(up->x());
    out.mutable_up()->set_y(up->y());
    out.mutable_up()->set_z(up->z());
  }
  return out;
}

v1::PointCloud MovedFrame(const PointCloud& frame, const Eigen::Isometry3d& camera_from_world,
                          const std::vector<bool>& hidden, double noise, std::mt19937_64* rng) {
  std::normal_distribution<double> n(0.0, noise > 0 ? noise : 1.0);
  v1::PointCloud out;
  v1::PointCloud2* pc = out.mutable_point_cloud2();
  pc->set_width(frame.width);
  pc->set_height(frame.height);
  const char* names[] = {"x", "y", "z"};
  for (std::uint32_t i = 0; i < 3; ++i) {
    v1::PointField* f = pc->add_fields();
    f->set_name(names[i]);
    f->set_offset(4 * i);
    f->set_datatype(7);  // FLOAT32
    f->set_count(1);
  }
  pc->set_point_step(12);
  pc->set_row_step(12 * frame.width);
  std::string data(12 * frame.points.size(), '\0');
  for (std::size_t i = 0; i < frame.points.size(); ++i) {
    Eigen::Vector3f xyz = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
    const Eigen::Vector3f& p = frame.points[i];
    if (p.allFinite() && (hidden.empty() || !hidden[i])) {
      Eigen::Vector3d q = camera_from_world * p.cast<double>();
      // A depth sensor's noise lies along the ray from the camera.
      if (noise > 0 && rng) q *= 1.0 + n(*rng) / q.norm();
      xyz = q.cast<float>();
    }
    std::memcpy(&data[12 * i], xyz.data(), 12);
  }
  pc->set_data(std::move(data));
  return out;
}

void SetTransform(const Eigen::Isometry3d& pose, v1::Transform* out) {
  const Eigen::Quaterniond q(pose.rotation());
  out->mutable_translation()->set_x(pose.translation().x());
  out->mutable_translation()->set_y(pose.translation().y());
  out->mutable_translation()->set_z(pose.translation().z());
  out->mutable_rotation()->set_x(q.x());
  out->mutable_rotation()->set_y(q.y());
  out->mutable_rotation()->set_z(q.z());
  out->mutable_rotation()->set_w(q.w());
}

}  // namespace orthonet
