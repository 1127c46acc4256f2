// Reading PCD (PCL's point cloud file format) from memory or from a file, with PCL's own reader.
// Malformed input gives INVALID_ARGUMENT, never a crash.
#pragma once

#include <string>
#include <string_view>

#include "orthonet/core/geometry/cloud.h"
#include "orthonet/core/status.h"

namespace orthonet {

// Decodes the bytes of a whole PCD file (DATA ascii, binary or binary_compressed) with fields
// x y z (rgb/rgba optional).
StatusOr<PointCloud> DecodePcd(std::string_view bytes);

// Reads and decodes a PCD file.
StatusOr<PointCloud> LoadPcdFile(const std::string& path);

}  // namespace orthonet
