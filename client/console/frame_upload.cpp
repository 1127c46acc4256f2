#include "frame_upload.h"

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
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
// `depth`: 16UC1 millimetres or 32FC1 metres; `colour`: BGR of its size, or empty.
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
      const float z = depth.type() == CV_32FC1 ? depth.at<float>(v, u)
                                               : depth.at<std::uint16_t>(v, u) / 1000.0f;
      if (!(z > 0) || !std::isfinite(z)) {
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

namespace {

float FloatAt(const std::string& data, std::size_t at) {
  float f;
  std::memcpy(&f, data.data() + at, sizeof f);
  return f;
}

std::optional<SceneFrame> PointCloud2Frame(const v1::PointCloud2& c, std::string* error) {
  int x = -1, y = -1, z = -1, rgb = -1;
  for (const v1::PointField& f : c.fields()) {
    const int offset = static_cast<int>(f.offset());
    if (f.name() == "x" && f.datatype() == 7) x = offset;
    if (f.name() == "y" && f.datatype() == 7) y = offset;
    if (f.name() == "z" && f.datatype() == 7) z = offset;
    if (f.name() == "rgb" || f.name() == "rgba") rgb = offset;
  }
  const std::size_t n = std::size_t{c.width()} * c.height();
  if (x < 0 || y < 0 || z < 0 || c.is_bigendian() || c.point_step() < 12 ||
      c.data().size() < (c.height() ? (c.height() - 1) * std::size_t{c.row_step()} : 0) +
                            std::size_t{c.width()} * c.point_step()) {
    *error = "the PointCloud2 frame has no little-endian FLOAT32 x, y, z to draw";
    return std::nullopt;
  }
  SceneFrame frame;
  frame.colour = rgb >= 0;
  frame.cloud.width = c.width();
  frame.cloud.height = c.height();
  frame.cloud.is_dense = false;
  frame.cloud.points.resize(n);
  for (std::uint32_t row = 0; row < c.height(); ++row) {
    for (std::uint32_t col = 0; col < c.width(); ++col) {
      const std::size_t at = row * std::size_t{c.row_step()} + col * std::size_t{c.point_step()};
      pcl::PointXYZRGB& p = frame.cloud.points[row * std::size_t{c.width()} + col];
      p.x = FloatAt(c.data(), at + static_cast<std::size_t>(x));
      p.y = FloatAt(c.data(), at + static_cast<std::size_t>(y));
      p.z = FloatAt(c.data(), at + static_cast<std::size_t>(z));
      if (frame.colour) {
        std::uint32_t packed;
        std::memcpy(&packed, c.data().data() + at + rgb, sizeof packed);
        p.r = (packed >> 16) & 0xff, p.g = (packed >> 8) & 0xff, p.b = packed & 0xff;
      }
    }
  }
  return frame;
}

}  // namespace

std::optional<SceneFrame> FrameOfCloud(const v1::PointCloud& cloud, std::string* error) {
  if (!cloud.pcd().empty()) return ReadPcdForPicture(cloud.pcd(), error);
  if (cloud.has_point_cloud2()) return PointCloud2Frame(cloud.point_cloud2(), error);
  if (cloud.has_depth()) {
    const v1::DepthImage& d = cloud.depth();
    const bool metres = d.encoding() == "32FC1";
    if ((!metres && d.encoding() != "16UC1" && d.encoding() != "mono16") || d.is_bigendian()) {
      *error = "a depth image of encoding '" + d.encoding() + "' cannot be drawn";
      return std::nullopt;
    }
    const std::size_t pixel = metres ? 4 : 2;
    const std::size_t step = d.step() ? d.step() : d.width() * pixel;
    if (d.data().size() < step * d.height() || d.width() == 0 || d.height() == 0) {
      *error = "the depth image holds fewer bytes than its size";
      return std::nullopt;
    }
    const cv::Mat depth(static_cast<int>(d.height()), static_cast<int>(d.width()),
                        metres ? CV_32FC1 : CV_16UC1, const_cast<char*>(d.data().data()), step);
    cv::Mat colour;
    if (d.rgb().size() == std::size_t{d.width()} * d.height() * 3) {
      const cv::Mat rgb(depth.rows, depth.cols, CV_8UC3, const_cast<char*>(d.rgb().data()));
      cv::cvtColor(rgb, colour, cv::COLOR_RGB2BGR);
    }
    return DepthFrame(depth, colour, d.fx(), d.fy(), d.cx() - d.crop_x(), d.cy() - d.crop_y());
  }
  SceneFrame frame;
  frame.colour = cloud.rgb().size() == std::size_t(cloud.xyz_size());
  for (int i = 0; i + 2 < cloud.xyz_size(); i += 3) {
    pcl::PointXYZRGB p;
    p.x = cloud.xyz(i), p.y = cloud.xyz(i + 1), p.z = cloud.xyz(i + 2);
    if (frame.colour) {
      p.r = static_cast<std::uint8_t>(cloud.rgb()[static_cast<std::size_t>(i)]);
      p.g = static_cast<std::uint8_t>(cloud.rgb()[static_cast<std::size_t>(i) + 1]);
      p.b = static_cast<std::uint8_t>(cloud.rgb()[static_cast<std::size_t>(i) + 2]);
    }
    frame.cloud.push_back(p);
  }
  return frame;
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
