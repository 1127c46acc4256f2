#include "orthonet/core/geometry/cloud.h"

namespace orthonet {

PointCloud CloudFromXyz(const float* xyz, std::size_t count_floats) {
  PointCloud cloud;
  cloud.points.reserve(count_floats / 3);
  for (std::size_t i = 0; i + 2 < count_floats; i += 3) {
    cloud.points.emplace_back(xyz[i], xyz[i + 1], xyz[i + 2]);
  }
  return cloud;
}

std::vector<float> CloudToXyz(const PointCloud& cloud) {
  std::vector<float> xyz;
  xyz.reserve(cloud.size() * 3);
  for (const auto& p : cloud.points) {
    xyz.insert(xyz.end(), {p.x(), p.y(), p.z()});
  }
  return xyz;
}

}  // namespace orthonet
