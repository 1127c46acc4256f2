// Header-only helper for robots that hold PCL clouds: converts any PCL point type with x, y, z
// (and, for PointXYZRGB-like types, r, g, b) to the wire PointCloud. Points with a non-finite
// coordinate (an organized cloud's pixels without depth) are left out. Include only where PCL
// is used; the client library itself does not depend on PCL.
#pragma once

#include <pcl/point_cloud.h>

#include <cmath>

#include <type_traits>

#include "orthonet/v1/orthonet.pb.h"

namespace orthonet {

template <typename PointT>
v1::PointCloud CloudFromPcl(const pcl::PointCloud<PointT>& cloud) {
  v1::PointCloud msg;
  msg.set_frame_id(cloud.header.frame_id);
  msg.mutable_xyz()->Reserve(static_cast<int>(cloud.size() * 3));
  auto finite = [](const PointT& p) {
    return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  };
  for (const PointT& p : cloud) {
    if (!finite(p)) continue;
    msg.add_xyz(p.x);
    msg.add_xyz(p.y);
    msg.add_xyz(p.z);
  }
  if constexpr (requires(const PointT& p) {
                  p.r;
                  p.g;
                  p.b;
                }) {
    std::string rgb;
    rgb.reserve(cloud.size() * 3);
    for (const PointT& p : cloud) {
      if (finite(p)) {
        rgb.append({static_cast<char>(p.r), static_cast<char>(p.g), static_cast<char>(p.b)});
      }
    }
    msg.set_rgb(std::move(rgb));
  }
  return msg;
}

}  // namespace orthonet
