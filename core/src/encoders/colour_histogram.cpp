#include "orthonet/core/encoders/colour_histogram.h"

#include <opencv2/imgproc.hpp>

namespace orthonet {

Descriptor ColourHistogram(const PointCloud& cloud, float weight) {
  Descriptor h(kColourBins, 0.0f);
  if (cloud.rgb.empty() || cloud.rgb.size() != cloud.points.size() || !(weight > 0)) return h;
  // One row of pixels for OpenCV's conversion (H, S, V each 0-255 with the _FULL variant).
  cv::Mat rgb(1, static_cast<int>(cloud.rgb.size()), CV_8UC3,
              const_cast<std::uint8_t*>(cloud.rgb.front().data()));
  cv::Mat hsv;
  cv::cvtColor(rgb, hsv, cv::COLOR_RGB2HSV_FULL);
  // Below these a colour's hue is noise (a Kinect's greys and shadows): counted by brightness.
  constexpr int kMinSaturation = 64, kMinValue = 48, kHighSaturation = 160;
  for (int i = 0; i < hsv.cols; ++i) {
    const cv::Vec3b p = hsv.at<cv::Vec3b>(0, i);
    const int s = p[1], v = p[2];
    if (s < kMinSaturation || v < kMinValue) {
      h[kColourHues * kColourSaturations + static_cast<std::size_t>(v * kColourGreys / 256)] += 1;
      continue;
    }
    const float pos = static_cast<float>(p[0]) * kColourHues / 256.0f - 0.5f;
    const float lower = std::floor(pos), frac = pos - lower;
    const auto bin = [](float b) {
      const int n = static_cast<int>(kColourHues);
      return static_cast<std::size_t>(((static_cast<int>(b) % n) + n) % n);
    };
    const std::size_t row = s >= kHighSaturation ? kColourHues : 0;
    h[row + bin(lower)] += 1 - frac;
    h[row + bin(lower + 1)] += frac;
  }
  const float scale = weight / static_cast<float>(cloud.rgb.size());
  for (float& x : h) x *= scale;
  return h;
}

}  // namespace orthonet
