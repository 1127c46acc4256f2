// PointCloud: one object's points as the core library sees them (no PCL types in the interface,
// so users of core do not pay for PCL's headers).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace orthonet {

struct PointCloud {
  std::vector<Eigen::Vector3f> points;
  // Empty, or one (r, g, b) per point.
  std::vector<std::array<std::uint8_t, 3>> rgb;
  std::string frame_id;
  // The direction that is up (against gravity) in these coordinates, unit length, when the sender
  // knows it (a robot's TF or IMU): PrepareObject frames the object upright about it.
  std::optional<Eigen::Vector3f> up;
  // An organized cloud (a depth frame, as scenes are decoded): width x height points in row-major
  // pixel order, the pixels without depth kept as NaN. 0 x 0: unorganized.
  std::uint32_t width = 0, height = 0;

  bool organized() const { return height > 1 && std::size_t{width} * height == points.size(); }
  std::size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
};

// Builds a cloud from flat x, y, z triples. The caller checks that xyz.size() % 3 == 0.
PointCloud CloudFromXyz(const float* xyz, std::size_t count_floats);

// Flat x, y, z triples of the cloud (the storage format of raw views).
std::vector<float> CloudToXyz(const PointCloud& cloud);

}  // namespace orthonet
