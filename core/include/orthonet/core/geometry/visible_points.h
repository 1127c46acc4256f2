// The points of a complete object model that one camera sees: hidden point removal (Katz, Tal and
// Basri, "Direct visibility of point sets", SIGGRAPH 2007). Each point is flipped about a sphere
// around the camera (p -> p + 2 (R - |p|) p / |p|, R = 10^radius_exponent x the farthest point);
// the points whose flips lie on the convex hull of the flipped set and the camera are visible.
// What a depth sensor gives of an object, made from a CAD cloud: for teaching a complete model as
// the partial views a robot will send, and for measuring partial views.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "orthonet/core/geometry/cloud.h"

namespace orthonet {

// Indices (ascending) of the points visible from `camera` (cloud coordinates). Empty when the cloud
// has fewer than 4 points or the hull cannot be built.
std::vector<std::size_t> VisiblePoints(const PointCloud& cloud, const Eigen::Vector3d& camera,
                                       double radius_exponent = 1.5);

// The visible points as a cloud of their own (colours kept).
PointCloud VisiblePart(const PointCloud& cloud, const Eigen::Vector3d& camera,
                       double radius_exponent = 1.5);

// `count` camera positions on the upper hemisphere (on the side of `up` in the cloud frame, above
// the object's centroid) at `distance` x the object's radius (the farthest point from the
// centroid), spread by a Fibonacci lattice: the viewpoints a robot looking down at a table has.
std::vector<Eigen::Vector3d> HemisphereViewpoints(
    const PointCloud& cloud, std::size_t count, double distance = 3.0,
    const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

}  // namespace orthonet
