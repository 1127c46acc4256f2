// CloudOfView: a view kept as storage keeps it (flat xyz, 3 colour bytes per point or none, its
// frame id) back as core's PointCloud, for a view taught by view_id, a Correct that frames a
// recent view again, and --reencode.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "orthonet/core/geometry/cloud.h"

namespace orthonet {

PointCloud CloudOfView(std::span<const float> xyz, std::span<const std::uint8_t> rgb,
                       const std::string& frame_id);

}  // namespace orthonet
