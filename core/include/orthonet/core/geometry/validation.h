// Input validation: everything a cloud must satisfy before it is described. Every rejection says
// what is wrong and what the caller can do about it.
#pragma once

#include "orthonet/core/geometry/cloud.h"
#include "orthonet/core/status.h"

namespace orthonet {

struct ValidationLimits {
  // Below this many points the principal axes and the projections are noise.
  std::size_t min_points = 16;
  // Upper bound per view; protects the daemon's memory and latency.
  std::size_t max_points = 2'000'000;
  // Coordinates beyond this magnitude are rejected (they overflow float arithmetic in the frame).
  double max_abs_coordinate = 1e9;
  // The spread along the 2nd principal axis must be at least this fraction of the spread along
  // the 1st, or the cloud is collinear and has no stable reference frame. A flat cloud (no spread
  // along the 3rd) is accepted: its plane gives X and Y, its normal Z.
  double min_relative_spread = 1e-5;

  // OK when every field is in its range; else INVALID_ARGUMENT naming the setting (as orthonetd
  // calls it) and what it accepts.
  Status Validate() const;
};

// Checks point count, finiteness, coordinate range, colour count and spread in two directions.
// Returns INVALID_ARGUMENT with an actionable message on the first problem found.
Status ValidateCloud(const PointCloud& cloud, const ValidationLimits& limits);

}  // namespace orthonet
