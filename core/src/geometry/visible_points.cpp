#include "orthonet/core/geometry/visible_points.h"

#include <pcl/point_types.h>

#include <pcl/surface/convex_hull.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace orthonet {

std::vector<std::size_t> VisiblePoints(const PointCloud& cloud, const Eigen::Vector3d& camera,
                                       double radius_exponent) {
  if (cloud.size() < 4) return {};
  double farthest = 0;
  for (const auto& p : cloud.points)
    farthest = std::max(farthest, (p.cast<double>() - camera).norm());
  if (!(farthest > 0)) return {};
  const double radius = std::pow(10.0, radius_exponent) * farthest;
  // Flipped points around the camera (at the origin), then the camera itself (the last point).
  auto flipped = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  flipped->reserve(cloud.size() + 1);
  for (const auto& p : cloud.points) {
    const Eigen::Vector3d d = p.cast<double>() - camera;
    const double n = d.norm();
    const Eigen::Vector3d f = n > 0 ? Eigen::Vector3d(d + 2.0 * (radius - n) * d / n) : d;
    flipped->push_back(pcl::PointXYZ(static_cast<float>(f.x()), static_cast<float>(f.y()),
                                     static_cast<float>(f.z())));
  }
  flipped->push_back(pcl::PointXYZ(0, 0, 0));
  pcl::ConvexHull<pcl::PointXYZ> hull;
  hull.setInputCloud(flipped);
  hull.setDimension(3);
  pcl::PointCloud<pcl::PointXYZ> vertices;
  hull.reconstruct(vertices);
  pcl::PointIndices on_hull;
  hull.getHullPointIndices(on_hull);
  std::vector<std::size_t> visible;
  visible.reserve(on_hull.indices.size());
  for (int i : on_hull.indices) {
    if (i >= 0 && static_cast<std::size_t>(i) < cloud.size()) {
      visible.push_back(static_cast<std::size_t>(i));
    }
  }
  std::sort(visible.begin(), visible.end());
  return visible;
}

PointCloud VisiblePart(const PointCloud& cloud, const Eigen::Vector3d& camera,
                       double radius_exponent) {
  PointCloud out;
  out.frame_id = cloud.frame_id;
  const bool colours = cloud.rgb.size() == cloud.size();
  for (std::size_t i : VisiblePoints(cloud, camera, radius_exponent)) {
    out.points.push_back(cloud.points[i]);
    if (colours) out.rgb.push_back(cloud.rgb[i]);
  }
  return out;
}

std::vector<Eigen::Vector3d> HemisphereViewpoints(const PointCloud& cloud, std::size_t count,
                                                  double distance, const Eigen::Vector3d& up) {
  std::vector<Eigen::Vector3d> out;
  if (cloud.empty() || count == 0) return out;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : cloud.points) c += p.cast<double>();
  c /= static_cast<double>(cloud.size());
  double radius = 0;
  for (const auto& p : cloud.points) radius = std::max(radius, (p.cast<double>() - c).norm());
  // The lattice is laid out about z and turned onto up (the identity for the default).
  const Eigen::Matrix3d turn =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), up.normalized())
          .toRotationMatrix();
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (std::size_t i = 0; i < count; ++i) {
    // Heights spread evenly over (0, 1]: equal areas of the hemisphere.
    const double z = 1.0 - (static_cast<double>(i) + 0.5) / static_cast<double>(count);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden * static_cast<double>(i);
    out.push_back(c + distance * radius *
                          (turn * Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z)));
  }
  return out;
}

}  // namespace orthonet
