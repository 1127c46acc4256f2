#include "orthonet/core/encoders/projection.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace orthonet {

const char* ViewPlaneName(ViewPlane view) {
  switch (view) {
    case ViewPlane::kFront:
      return "front";
    case ViewPlane::kTop:
      return "top";
    case ViewPlane::kRightSide:
      return "right-side";
  }
  return "?";
}

OrthographicViews ProjectOrthographic(const std::vector<Eigen::Vector3f>& local,
                                      const ReferenceFrame& frame,
                                      std::span<const Eigen::Vector3f> normals) {
  OrthographicViews out;
  const double side = frame.largest_edge();
  out.side = side;
  const double inv = side > 0 ? 1.0 / side : 0.0;
  const Eigen::Vector3d c = frame.box_center_local();
  const Eigen::Vector3d lo = frame.box_min, hi = frame.box_max;
  for (auto& v : out.views) v.reserve(local.size());
  auto unit = [&](double value, int axis) {  // plane coordinate in [0, 1], centred on the box
    return static_cast<float>(std::clamp(0.5 + (value - c(axis)) * inv, 0.0, 1.0));
  };
  assert(normals.empty() || normals.size() == local.size());
  const bool shaded = !normals.empty() && normals.size() == local.size();
  // A point without a normal (the zero vector) is drawn as if it faced the observer.
  auto shade = [&](std::size_t i, int axis) {
    if (!shaded || normals[i].isZero()) return 1.0f;
    return std::min(1.0f, std::abs(normals[i](axis)));
  };
  for (std::size_t i = 0; i < local.size(); ++i) {
    const double x = local[i].x(), y = local[i].y(), z = local[i].z();
    // Depth: distance from the face of the box that looks at the observer, over the plane side.
    out.views[0].push_back(
        {unit(x, 0), unit(z, 2), static_cast<float>((y - lo(1)) * inv), shade(i, 1)});
    out.views[1].push_back(
        {unit(x, 0), unit(y, 1), static_cast<float>((hi(2) - z) * inv), shade(i, 2)});
    out.views[2].push_back(
        {unit(y, 1), unit(z, 2), static_cast<float>((hi(0) - x) * inv), shade(i, 0)});
  }
  return out;
}

}  // namespace orthonet
