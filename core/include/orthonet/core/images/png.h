// PNG files of 8-bit images, through libpng's simplified API. OpenCV's imgcodecs would do the
// same, but Debian builds it with GDAL, DICOM and a dozen other formats: linking it costs every
// process that does about 140 more shared libraries, 0.13 s of CPU at start (0.27 s under ASan),
// measured in docs/results/build.md. libpng alone costs 2.5 ms.
#pragma once

#include <string>
#include <string_view>

#include <opencv2/core/mat.hpp>

#include "orthonet/core/status.h"

namespace orthonet {

// A CV_8UC1 image as a grey PNG, a CV_8UC3 one (OpenCV's BGR order) as an RGB PNG; the pixel
// values are kept exactly. Any other type is INVALID_ARGUMENT.
StatusOr<std::string> EncodePng(const cv::Mat& image);

// A PNG file's pixels: CV_8UC1 for a grey file, CV_8UC3 (BGR) for a colour one, exactly as stored
// for 8-bit files without alpha (a file with alpha is composited onto black, as libpng does).
// 16-bit files and bytes that are not a PNG are INVALID_ARGUMENT, with libpng's reason.
StatusOr<cv::Mat> DecodePng(std::string_view bytes);

}  // namespace orthonet
