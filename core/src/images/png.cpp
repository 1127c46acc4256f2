#include "orthonet/core/images/png.h"

#include <png.h>

#include <cstring>

namespace orthonet {

namespace {

// png_image_free on every way out: the simplified API holds its read state until then.
struct ImageGuard {
  png_image* image;
  ~ImageGuard() { png_image_free(image); }
};

png_image BlankImage() {
  png_image image;
  std::memset(&image, 0, sizeof(image));
  image.version = PNG_IMAGE_VERSION;
  return image;
}

}  // namespace

StatusOr<std::string> EncodePng(const cv::Mat& image) {
  if (image.empty() || (image.type() != CV_8UC1 && image.type() != CV_8UC3)) {
    return InvalidArgument("a PNG holds an 8-bit grey or BGR image here, not OpenCV type " +
                           std::to_string(image.type()) + " of " + std::to_string(image.cols) +
                           "x" + std::to_string(image.rows));
  }
  png_image png = BlankImage();
  ImageGuard guard{&png};
  png.width = static_cast<png_uint_32>(image.cols);
  png.height = static_cast<png_uint_32>(image.rows);
  png.format = image.channels() == 1 ? PNG_FORMAT_GRAY : PNG_FORMAT_BGR;
  const auto stride = static_cast<png_int_32>(image.step[0]);
  // Encoded once into libpng's bound on the file's size (a sizing call would encode it twice).
  png_alloc_size_t size = PNG_IMAGE_PNG_SIZE_MAX(png);
  std::string out(size, '\0');
  if (!png_image_write_to_memory(&png, out.data(), &size, 0, image.data, stride, nullptr)) {
    return Internal(std::string("libpng cannot encode the image: ") + png.message);
  }
  out.resize(size);
  return out;
}

StatusOr<cv::Mat> DecodePng(std::string_view bytes) {
  png_image png = BlankImage();
  ImageGuard guard{&png};
  if (!png_image_begin_read_from_memory(&png, bytes.data(), bytes.size())) {
    return InvalidArgument(std::string("not a PNG file: ") + png.message);
  }
  if (png.format & PNG_FORMAT_FLAG_LINEAR) {
    return InvalidArgument("a 16-bit PNG file; only 8-bit ones are read here");
  }
  const bool colour = (png.format & PNG_FORMAT_FLAG_COLOR) != 0;
  png.format = colour ? PNG_FORMAT_BGR : PNG_FORMAT_GRAY;
  cv::Mat out(static_cast<int>(png.height), static_cast<int>(png.width),
              colour ? CV_8UC3 : CV_8UC1);
  if (!png_image_finish_read(&png, nullptr, out.data, static_cast<png_int_32>(out.step[0]),
                             nullptr)) {
    return InvalidArgument(std::string("a broken PNG file: ") + png.message);
  }
  return out;
}

}  // namespace orthonet
