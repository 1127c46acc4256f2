#include "app/stored_view_cloud.h"

namespace orthonet {

PointCloud CloudOfView(std::span<const float> xyz, std::span<const std::uint8_t> rgb,
                       const std::string& frame_id) {
  PointCloud cloud = CloudFromXyz(xyz.data(), xyz.size());
  // Colour only where every point has its three bytes (views taught without colour have none).
  if (rgb.size() == 3 * cloud.points.size()) {
    cloud.rgb.reserve(cloud.points.size());
    for (std::size_t i = 0; i + 2 < rgb.size(); i += 3) {
      cloud.rgb.push_back({rgb[i], rgb[i + 1], rgb[i + 2]});
    }
  }
  cloud.frame_id = frame_id;
  return cloud;
}

}  // namespace orthonet
