#include "frame_upload.h"

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace orthonet::console {
namespace {

std::optional<double> PositiveField(const httplib::Request& req, const std::string& name,
                                    std::string* error) {
  const std::string text = req.has_file(name) ? req.get_file_value(name).content : "";
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(value) || value <= 0) {
    *error = "a depth image needs its camera's " + name +
             " in pixels, a number > 0 (the CameraInfo's K), got '" + text + "'";
    return std::nullopt;
  }
  return value;
}

// The depth image's points, as the daemon back-projects them (pinhole, depth 0 = no point).
SceneFrame DepthFrame(const cv::Mat& depth, const cv::Mat& colour, double fx, double fy, double cx,
                      double cy) {
  SceneFrame frame;
  frame.colour = !colour.empty();
  frame.cloud.width = static_cast<std::uint32_t>(depth.cols);
  frame.cloud.height = static_cast<std::uint32_t>(depth.rows);
  frame.cloud.is_dense = false;
  frame.cloud.points.resize(static_cast<std::size_t>(depth.cols) * depth.rows);
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      pcl::PointXYZRGB& p = frame.cloud.at(u, v);
      const float z = depth.at<std::uint16_t>(v, u) / 1000.0f;
      if (z <= 0) {
        p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
        continue;
      }
      p.x = static_cast<float>((u - cx) * z / fx);
      p.y = static_cast<float>((v - cy) * z / fy);
      p.z = z;
      if (frame.colour) {
        const cv::Vec3b bgr = colour.at<cv::Vec3b>(v, u);
        p.r = bgr[2], p.g = bgr[1], p.b = bgr[0];
      }
    }
  }
  return frame;
}

std::optional<UploadedFrame> DepthUpload(const httplib::Request& req, std::string* error) {
  const std::string& bytes = req.get_file_value("frame").content;
  const cv::Mat depth = cv::imdecode(
      cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data())),
      cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  if (depth.empty()) {
    *error = "the depth image is not an image file OpenCV can read (send a 16-bit PNG)";
    return std::nullopt;
  }
  if (depth.type() != CV_16UC1) {
    *error =
        "the depth image must be a 16-bit one-channel PNG of millimetres (as a Kinect "
        "gives), got " +
        std::to_string(depth.elemSize1() * 8) + "-bit with " + std::to_string(depth.channels()) +
        " channel(s)";
    return std::nullopt;
  }
  const auto fx = PositiveField(req, "fx", error);
  const auto fy = fx ? PositiveField(req, "fy", error) : std::nullopt;
  const auto cx = fy ? PositiveField(req, "cx", error) : std::nullopt;
  const auto cy = cx ? PositiveField(req, "cy", error) : std::nullopt;
  if (!cy) return std::nullopt;
  cv::Mat colour;
  if (req.has_file("colour") && !req.get_file_value("colour").content.empty()) {
    const std::string& c = req.get_file_value("colour").content;
    colour =
        cv::imdecode(cv::Mat(1, static_cast<int>(c.size()), CV_8UC1, const_cast<char*>(c.data())),
                     cv::IMREAD_COLOR);
    if (colour.empty() || colour.size() != depth.size()) {
      *error = "the colour image must be a PNG or JPEG of the depth image's size (" +
               std::to_string(depth.cols) + " x " + std::to_string(depth.rows) + ")";
      return std::nullopt;
    }
  }
  UploadedFrame out;
  v1::DepthImage* d = out.cloud.mutable_depth();
  d->set_width(static_cast<std::uint32_t>(depth.cols));
  d->set_height(static_cast<std::uint32_t>(depth.rows));
  d->set_encoding("16UC1");
  d->set_is_bigendian(false);  // OpenCV's Mat holds the host's order: little-endian here
  d->set_data(depth.data, depth.total() * depth.elemSize());
  d->set_fx(*fx), d->set_fy(*fy), d->set_cx(*cx), d->set_cy(*cy);
  if (!colour.empty()) {
    cv::Mat rgb;
    cv::cvtColor(colour, rgb, cv::COLOR_BGR2RGB);
    d->set_rgb(rgb.data, rgb.total() * rgb.elemSize());
  }
  out.picture = DepthFrame(depth, colour, *fx, *fy, *cx, *cy);
  return out;
}

}  // namespace

std::optional<UploadedFrame> ReadUploadedFrame(const httplib::Request& req, std::string* error) {
  if (!req.is_multipart_form_data() || !req.has_file("frame") ||
      req.get_file_value("frame").content.empty()) {
    *error = "choose a frame to upload: a PCD file or a depth image";
    return std::nullopt;
  }
  const std::string kind = req.has_file("kind") ? req.get_file_value("kind").content : "pcd";
  if (kind == "depth") return DepthUpload(req, error);
  if (kind != "pcd") {
    *error = "kind must be pcd or depth, got '" + kind + "'";
    return std::nullopt;
  }
  UploadedFrame out;
  out.pcd = req.get_file_value("frame").content;
  out.cloud.set_pcd(out.pcd);
  return out;
}

std::optional<SceneFrame> ReadPcdForPicture(const std::string& pcd, std::string* error) {
  namespace fs = std::filesystem;
  std::string pattern = (fs::temp_directory_path() / "orthonet-console-XXXXXX").string();
  if (!::mkdtemp(pattern.data())) {
    *error = "cannot make a temporary folder for the picture";
    return std::nullopt;
  }
  const fs::path dir = pattern, file = dir / "frame.pcd";
  std::optional<SceneFrame> frame;
  if (std::ofstream(file, std::ios::binary).write(pcd.data(), static_cast<long>(pcd.size()))) {
    frame = ReadSceneFrame(file.string(), error);
  } else {
    *error = "cannot write the frame to " + file.string();
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  return frame;
}

}  // namespace orthonet::console
