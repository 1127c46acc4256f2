#include "orthonet/core/encoders/colour_view.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace orthonet {

cv::Mat RenderColourView(const PointCloud& cloud, int side, float margin) {
  if (cloud.rgb.empty() || cloud.rgb.size() != cloud.points.size() || side <= 0) return {};
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  std::size_t n = 0;
  for (const Eigen::Vector3f& p : cloud.points) {
    if (!p.allFinite()) continue;
    centre += p;
    ++n;
  }
  if (n == 0) return {};
  centre /= static_cast<float>(n);
  // The line of sight from the camera (the origin) to the object, and the image axes around it
  // closest to the camera's own (x right, y down).
  const Eigen::Vector3f z =
      centre.norm() > 1e-6f ? Eigen::Vector3f(centre.normalized()) : Eigen::Vector3f::UnitZ();
  Eigen::Vector3f x = Eigen::Vector3f::UnitY().cross(z);
  if (x.norm() < 1e-6f) x = Eigen::Vector3f::UnitX();
  x.normalize();
  const Eigen::Vector3f y = z.cross(x);
  std::vector<float> u, v, depth;
  u.reserve(n);
  v.reserve(n);
  depth.reserve(n);
  float umin = std::numeric_limits<float>::max(), umax = -umin, vmin = umin, vmax = -umin;
  for (const Eigen::Vector3f& p : cloud.points) {
    const Eigen::Vector3f d = p - centre;
    u.push_back(p.allFinite() ? d.dot(x) : std::numeric_limits<float>::quiet_NaN());
    v.push_back(p.allFinite() ? d.dot(y) : 0.0f);
    depth.push_back(p.allFinite() ? d.dot(z) : 0.0f);
    if (!p.allFinite()) continue;
    umin = std::min(umin, u.back());
    umax = std::max(umax, u.back());
    vmin = std::min(vmin, v.back());
    vmax = std::max(vmax, v.back());
  }
  const float extent = std::max({umax - umin, vmax - vmin, 1e-6f});
  const float inner = static_cast<float>(side) * (1.0f - 2.0f * std::clamp(margin, 0.0f, 0.4f));
  const float scale = inner / extent;
  // Discs about as wide as the points' spacing on the object, so that its surface is closed.
  const float spacing = inner / std::sqrt(static_cast<float>(n));
  const int radius = std::clamp(static_cast<int>(std::lround(spacing * 0.75f)), 1, side / 20 + 1);
  cv::Mat image(side, side, CV_8UC3, cv::Scalar(255, 255, 255));
  std::vector<float> zbuf(static_cast<std::size_t>(side) * side,
                          std::numeric_limits<float>::infinity());
  const float uc = (umin + umax) / 2, vc = (vmin + vmax) / 2;
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    if (std::isnan(u[i])) continue;
    const int px = static_cast<int>(std::lround((u[i] - uc) * scale + side / 2.0f));
    const int py = static_cast<int>(std::lround((v[i] - vc) * scale + side / 2.0f));
    const auto& c = cloud.rgb[i];
    for (int dy = -radius; dy <= radius; ++dy) {
      for (int dx = -radius; dx <= radius; ++dx) {
        if (dx * dx + dy * dy > radius * radius) continue;
        const int qx = px + dx, qy = py + dy;
        if (qx < 0 || qy < 0 || qx >= side || qy >= side) continue;
        float& zb = zbuf[static_cast<std::size_t>(qy) * side + qx];
        if (depth[i] >= zb) continue;
        zb = depth[i];
        image.at<cv::Vec3b>(qy, qx) = cv::Vec3b(c[2], c[1], c[0]);
      }
    }
  }
  return image;
}

}  // namespace orthonet
