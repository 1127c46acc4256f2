// Random rigid transforms and scalings for invariance tests (seeded: failures are repeatable).
#pragma once

#include <Eigen/Geometry>
#include <random>

#include "orthonet/core/geometry/cloud.h"

namespace orthonet::testing {

inline Eigen::Matrix3d RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

// p -> s * R * p + t for every point.
inline PointCloud Transform(const PointCloud& in, const Eigen::Matrix3d& r,
                            const Eigen::Vector3d& t, double s) {
  PointCloud out = in;
  for (auto& p : out.points) p = (s * (r * p.cast<double>()) + t).cast<float>();
  return out;
}

}  // namespace orthonet::testing
