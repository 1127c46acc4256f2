#include "orthonet/core/sensors/depth_image.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/rgbd/depth.hpp>

namespace orthonet {

StatusOr<PointCloud> CloudFromDepthImage(const DepthImage& image, std::size_t max_pixels,
                                         bool organized) {
  if (image.width == 0 || image.height == 0) {
    return InvalidArgument("depth image has no pixels; set width and height");
  }
  const std::size_t pixels = std::size_t{image.width} * image.height;
  if (pixels > max_pixels) {
    return InvalidArgument("depth image has " + std::to_string(pixels) + " pixels; at most " +
                           std::to_string(max_pixels) + " are accepted");
  }
  int type = 0;
  std::size_t bytes = 0;
  if (image.encoding == "16UC1" || image.encoding == "mono16") {
    type = CV_16UC1;
    bytes = 2;
  } else if (image.encoding == "32FC1") {
    type = CV_32FC1;
    bytes = 4;
  } else {
    return InvalidArgument("depth image encoding '" + image.encoding +
                           "' is not read; send 16UC1 (uint16 millimetres) or 32FC1 (float32 "
                           "metres), as sensor_msgs/Image names them");
  }
  const std::size_t step = image.step ? image.step : image.width * bytes;
  if (step < image.width * bytes) {
    return InvalidArgument("depth image step " + std::to_string(step) + " is shorter than a row (" +
                           std::to_string(image.width) + " pixels x " + std::to_string(bytes) +
                           " bytes)");
  }
  if (image.data.size() != step * image.height) {
    return InvalidArgument("depth image data has " + std::to_string(image.data.size()) +
                           " bytes; " + std::to_string(image.height) + " rows of step " +
                           std::to_string(step) + " need " + std::to_string(step * image.height));
  }
  if (!image.mask.empty() && image.mask.size() != pixels) {
    return InvalidArgument("depth image mask has " + std::to_string(image.mask.size()) +
                           " bytes for " + std::to_string(pixels) +
                           " pixels; send one byte per pixel or none");
  }
  if (!image.rgb.empty() && image.rgb.size() != 3 * pixels) {
    return InvalidArgument("depth image rgb has " + std::to_string(image.rgb.size()) +
                           " bytes for " + std::to_string(pixels) +
                           " pixels; send 3 bytes (r, g, b) per pixel or none");
  }
  for (double f : {image.fx, image.fy}) {
    if (!(std::isfinite(f) && f > 0)) {
      return InvalidArgument(
          "depth image needs its camera's focal lengths fx and fy (pixels, > 0; "
          "CameraInfo K[0] and K[4])");
    }
  }
  if (!std::isfinite(image.cx) || !std::isfinite(image.cy)) {
    return InvalidArgument("depth image's principal point cx, cy is not finite");
  }
  if (image.min_depth < 0 || image.max_depth < 0 ||
      (image.max_depth > 0 && image.max_depth < image.min_depth)) {
    return InvalidArgument("depth image's min_depth and max_depth must be >= 0, min <= max");
  }

  // The bytes as an OpenCV image (copied when they need swapping or aligning).
  cv::Mat depth(static_cast<int>(image.height), static_cast<int>(image.width), type);
  for (std::uint32_t row = 0; row < image.height; ++row) {
    std::memcpy(depth.ptr(static_cast<int>(row)), image.data.data() + row * step,
                image.width * bytes);
  }
  if (image.is_bigendian) {
    for (int row = 0; row < depth.rows; ++row) {
      auto* p = depth.ptr<std::uint8_t>(row);
      for (std::size_t i = 0; i < image.width; ++i)
        std::reverse(p + i * bytes, p + (i + 1) * bytes);
    }
  }
  // A crop keeps the full image's intrinsics: its principal point moves by the offset.
  const cv::Matx33d k(image.fx, 0, image.cx - image.crop_x, 0, image.fy, image.cy - image.crop_y, 0,
                      0, 1);
  // Organized, CV_32FC3 in metres (a float K makes 16-bit millimetres come out as float too);
  // no-depth pixels are NaN or z = 0.
  cv::Mat points;
  cv::rgbd::depthTo3d(depth, cv::Mat(cv::Matx33f(k)), points);
  PointCloud cloud;
  if (organized) {
    cloud.width = image.width;
    cloud.height = image.height;
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const bool colour = !image.rgb.empty();
  for (int v = 0; v < points.rows; ++v) {
    const auto* row = points.ptr<cv::Vec3f>(v);
    for (int u = 0; u < points.cols; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * image.width + static_cast<std::size_t>(u);
      const cv::Vec3f& p = row[u];
      const bool keep = (image.mask.empty() || image.mask[i] != 0) && std::isfinite(p[0]) &&
                        std::isfinite(p[1]) && std::isfinite(p[2]) && p[2] > 0 &&
                        p[2] >= image.min_depth && !(image.max_depth > 0 && p[2] > image.max_depth);
      if (!keep && !organized) continue;
      if (keep) {
        cloud.points.emplace_back(p[0], p[1], p[2]);
      } else {
        cloud.points.emplace_back(nan, nan, nan);
      }
      if (colour) {
        cloud.rgb.push_back({static_cast<std::uint8_t>(image.rgb[3 * i]),
                             static_cast<std::uint8_t>(image.rgb[3 * i + 1]),
                             static_cast<std::uint8_t>(image.rgb[3 * i + 2])});
      }
    }
  }
  return cloud;
}

}  // namespace orthonet
