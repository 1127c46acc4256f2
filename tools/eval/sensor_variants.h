// What a robot's sensor makes of a clean CAD cloud, for measuring how recognition holds up: the
// side one camera sees, Gaussian noise, and the stray points a segmentation mask leaks. Every
// variant is a function of the cloud and a seeded generator, so a run can be repeated exactly.
#pragma once

#include <random>
#include <string>

#include "orthonet/core/geometry/cloud.h"
#include "orthonet/core/status.h"

namespace orthonet {

enum class SensorVariant {
  kClean,     // as stored
  kNoise,     // Gaussian, sigma = 1% of the box diagonal, on every coordinate
  kPartial,   // the points a camera sees (hidden point removal) from a random viewpoint on the
              // upper hemisphere at 3 object radii
  kOutliers,  // 3% extra points, uniform in a box 3x the object's, centred 1.5 box diagonals
              // away along a random direction
};

const char* SensorVariantName(SensorVariant v);
StatusOr<SensorVariant> ParseSensorVariant(const std::string& name);

PointCloud WithNoise(const PointCloud& cloud, double sigma_of_diagonal, std::mt19937_64& rng);
PointCloud SeenFromAbove(const PointCloud& cloud, std::mt19937_64& rng);
PointCloud WithOutliers(const PointCloud& cloud, double fraction, std::mt19937_64& rng);

// The variant with the parameters.
PointCloud MakeVariant(const PointCloud& cloud, SensorVariant v, std::mt19937_64& rng);

}  // namespace orthonet
