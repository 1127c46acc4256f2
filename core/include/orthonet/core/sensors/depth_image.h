// Depth images, as a depth camera's driver publishes them (sensor_msgs/Image with its
// CameraInfo): back-projected into a cloud in the camera's optical frame (x right, y down, z
// forward), the pixels without depth dropped.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "orthonet/core/geometry/cloud.h"
#include "orthonet/core/status.h"

namespace orthonet {

struct DepthImage {
  std::uint32_t width = 0, height = 0;
  // "16UC1" (uint16 millimetres; "mono16" is taken as the same) or "32FC1" (float32 metres), the
  // encodings of sensor_msgs/Image.
  std::string encoding;
  bool is_bigendian = false;
  std::uint32_t step = 0;  // bytes per row; 0 = width x bytes per pixel
  std::string_view data;   // not owned
  // Pinhole intrinsics of the full image (CameraInfo K: fx, fy, cx, cy), pixels.
  double fx = 0, fy = 0, cx = 0, cy = 0;
  // Where this image's top-left pixel lies in the full image, when it is a crop.
  std::uint32_t crop_x = 0, crop_y = 0;
  // Empty, or one byte per pixel (row-major, tightly packed): only pixels whose byte is not 0 (the
  // object's segmentation mask) become points.
  std::string_view mask;
  // Empty, or 3 bytes (r, g, b) per pixel registered to the depth, row-major, tightly packed.
  std::string_view rgb;
  // Depths outside [min_depth, max_depth] metres are dropped as well (0 = no bound).
  double min_depth = 0, max_depth = 0;
};

// The points of every pixel with a depth (not 0, not NaN, within the bounds) that the mask keeps.
// INVALID_ARGUMENT, saying what to fix, for sizes that do not match, an unknown encoding, missing
// intrinsics or a too large image (more than max_pixels).
// `organized`: every pixel becomes a point, NaN where it has no depth, and the cloud keeps the
// image's width and height (a scene's pixels).
StatusOr<PointCloud> CloudFromDepthImage(const DepthImage& image,
                                         std::size_t max_pixels = 16'000'000,
                                         bool organized = false);

}  // namespace orthonet
