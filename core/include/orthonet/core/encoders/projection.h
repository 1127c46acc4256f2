// The three orthographic projections of OrthographicNet (front, top, right-side) on square planes
// whose side is the largest edge of the object's bounding box, centred on the box centre.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "orthonet/core/geometry/reference_frame.h"

namespace orthonet {

enum class ViewPlane {
  kFront = 0,      // XoZ plane, seen from -Y: u = X, v = Z
  kTop = 1,        // XoY plane, seen from +Z: u = X, v = Y
  kRightSide = 2,  // YoZ plane, seen from +X: u = Y, v = Z
};
inline constexpr std::array<ViewPlane, 3> kAllViews = {ViewPlane::kFront, ViewPlane::kTop,
                                                       ViewPlane::kRightSide};
const char* ViewPlaneName(ViewPlane view);

// One point on a projection plane. u, v in [0, 1] across the square plane (0.5 = box centre);
// depth in [0, 1] is the distance from the plane (0 = the face nearest the observer); shade in
// [0, 1] is |cos| of the angle between the point's surface normal and the view direction (1 where
// the surface faces the observer or where no normals were given or the point has none).
struct ProjectedPoint {
  float u;
  float v;
  float depth;
  float shade = 1.0f;
};

struct OrthographicViews {
  std::array<std::vector<ProjectedPoint>, 3> views;  // indexed by ViewPlane
  double side = 0;                                   // plane side, cloud units
  const std::vector<ProjectedPoint>& operator[](ViewPlane v) const {
    return views[static_cast<int>(v)];
  }
};

// Projects object-frame points (ToLocalPoints) onto the three planes. `normals`, empty or one per
// point in the same frame (EstimateNormals), give each projected point its shade (any other
// count is a caller's bug: asserted, and ignored in release builds).
OrthographicViews ProjectOrthographic(const std::vector<Eigen::Vector3f>& local,
                                      const ReferenceFrame& frame,
                                      std::span<const Eigen::Vector3f> normals = {});

}  // namespace orthonet
