// VfhEncoder: PCL's Viewpoint Feature Histogram (Rusu et al. 2010) as a peer baseline in the same
// harness as GOOD and OrthographicNet. 308 bins. Normals are estimated with a radius of a fixed
// fraction of the box diagonal (5 % leaves points without normals on the 1,024-point ModelNet10
// clouds; 16 % was found to work), and the viewpoint is placed off the centroid along the object's
// Z axis, so the descriptor follows the object frame rather than the sensor.
#pragma once

#include "orthonet/core/status.h"

#include "orthonet/core/encoders/encoder.h"
#include "orthonet/core/encoders/encoder_defaults.h"

namespace orthonet {

struct VfhOptions {
  float normal_radius = 0.16f;      // fraction of the bounding-box diagonal
  float viewpoint_distance = 2.0f;  // viewpoint = centroid + this * diagonal * Z axis

  // OK when every field is in its range; else INVALID_ARGUMENT naming the setting (as orthonetd
  // calls it) and what it accepts.
  Status Validate() const;
};

class VfhEncoder final : public Encoder {
 public:
  explicit VfhEncoder(VfhOptions options) : options_(options) {}
  std::string name() const override { return "vfh"; }
  std::string fingerprint() const override;
  std::size_t dimension() const override { return 308; }
  float default_unknown_distance() const override { return kVfhUnknownDistance; }
  NeighbourRule default_neighbour_rule() const override { return kVfhDefaults.rule; }
  StoredFrames default_stored_frames() const override { return kVfhDefaults.stored_frames; }
  StatusOr<Descriptor> Encode(const PreparedObject& object) const override;

 private:
  VfhOptions options_;
};

}  // namespace orthonet
