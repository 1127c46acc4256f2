#include "sensor_variants.h"

#include <cmath>
#include <numbers>

#include "orthonet/core/geometry/visible_points.h"

namespace orthonet {
namespace {

struct Box {
  Eigen::Vector3d lo, hi;
  Eigen::Vector3d size() const { return hi - lo; }
  Eigen::Vector3d centre() const { return 0.5 * (lo + hi); }
};

Box BoxOf(const PointCloud& cloud) {
  Box b{cloud.points.front().cast<double>(), cloud.points.front().cast<double>()};
  for (const auto& p : cloud.points) {
    b.lo = b.lo.cwiseMin(p.cast<double>());
    b.hi = b.hi.cwiseMax(p.cast<double>());
  }
  return b;
}

Eigen::Vector3d RandomDirection(std::mt19937_64& rng, bool upper) {
  std::normal_distribution<double> n(0.0, 1.0);
  for (;;) {
    Eigen::Vector3d d(n(rng), n(rng), n(rng));
    if (upper) d.z() = std::abs(d.z());
    if (d.norm() > 1e-9) return d.normalized();
  }
}

}  // namespace

const char* SensorVariantName(SensorVariant v) {
  switch (v) {
    case SensorVariant::kClean:
      return "clean";
    case SensorVariant::kNoise:
      return "noise";
    case SensorVariant::kPartial:
      return "partial";
    case SensorVariant::kOutliers:
      return "outliers";
  }
  return "?";
}

StatusOr<SensorVariant> ParseSensorVariant(const std::string& name) {
  for (SensorVariant v : {SensorVariant::kClean, SensorVariant::kNoise, SensorVariant::kPartial,
                          SensorVariant::kOutliers}) {
    if (name == SensorVariantName(v)) return v;
  }
  return InvalidArgument("unknown variant '" + name + "' (clean, noise, partial or outliers)");
}

PointCloud WithNoise(const PointCloud& cloud, double sigma_of_diagonal, std::mt19937_64& rng) {
  if (cloud.empty()) return cloud;
  const double sigma = sigma_of_diagonal * BoxOf(cloud).size().norm();
  std::normal_distribution<float> n(0.0f, static_cast<float>(sigma));
  PointCloud out = cloud;
  for (auto& p : out.points) p += Eigen::Vector3f(n(rng), n(rng), n(rng));
  return out;
}

PointCloud SeenFromAbove(const PointCloud& cloud, std::mt19937_64& rng) {
  if (cloud.empty()) return cloud;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : cloud.points) c += p.cast<double>();
  c /= static_cast<double>(cloud.size());
  double radius = 0;
  for (const auto& p : cloud.points) radius = std::max(radius, (p.cast<double>() - c).norm());
  return VisiblePart(cloud, c + 3.0 * radius * RandomDirection(rng, true));
}

PointCloud WithOutliers(const PointCloud& cloud, double fraction, std::mt19937_64& rng) {
  if (cloud.empty()) return cloud;
  const Box b = BoxOf(cloud);
  const Eigen::Vector3d centre = b.centre() + 1.5 * b.size().norm() * RandomDirection(rng, false);
  const Eigen::Vector3d half = 1.5 * b.size();  // a box 3x the object's
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  PointCloud out = cloud;
  const auto extra =
      static_cast<std::size_t>(std::lround(fraction * static_cast<double>(cloud.size())));
  for (std::size_t i = 0; i < extra; ++i) {
    const Eigen::Vector3d p = centre + Eigen::Vector3d(u(rng), u(rng), u(rng)).cwiseProduct(half);
    out.points.push_back(p.cast<float>());
    if (!out.rgb.empty()) out.rgb.push_back({128, 128, 128});
  }
  return out;
}

PointCloud MakeVariant(const PointCloud& cloud, SensorVariant v, std::mt19937_64& rng) {
  switch (v) {
    case SensorVariant::kClean:
      return cloud;
    case SensorVariant::kNoise:
      return WithNoise(cloud, 0.01, rng);
    case SensorVariant::kPartial:
      return SeenFromAbove(cloud, rng);
    case SensorVariant::kOutliers:
      return WithOutliers(cloud, 0.03, rng);
  }
  return cloud;
}

}  // namespace orthonet
