#include "scene_picture/scene_picture.h"

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <jpeglib.h>
#include <png.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <functional>
#include <opencv2/imgproc.hpp>

namespace orthonet {
namespace {

using Project = std::function<cv::Point2f(const Eigen::Vector3f&)>;

const std::array<cv::Scalar, 8> kPalette = {  // BGR
    cv::Scalar(60, 180, 255),  cv::Scalar(255, 160, 40), cv::Scalar(80, 220, 80),
    cv::Scalar(200, 80, 255),  cv::Scalar(60, 60, 240),  cv::Scalar(240, 240, 60),
    cv::Scalar(160, 255, 200), cv::Scalar(255, 100, 160)};

Eigen::Vector3f V(const v1::Vector3& v) {
  return Eigen::Vector3f(static_cast<float>(v.x()), static_cast<float>(v.y()),
                         static_cast<float>(v.z()));
}

// The pinhole camera that best explains an organized cloud: u = fx x / z + cx (least squares).
Project FitPinhole(const pcl::PointCloud<pcl::PointXYZRGB>& cloud) {
  double su = 0, sa = 0, saa = 0, sau = 0, sv = 0, sb = 0, sbb = 0, sbv = 0, n = 0;
  for (std::uint32_t v = 0; v < cloud.height; v += 2) {
    for (std::uint32_t u = 0; u < cloud.width; u += 2) {
      const auto& p = cloud.at(u, v);
      if (!std::isfinite(p.z) || std::abs(p.z) < 1e-6f) continue;
      const double a = p.x / p.z, b = p.y / p.z;
      sa += a, saa += a * a, sau += a * u, su += u;
      sb += b, sbb += b * b, sbv += b * v, sv += v;
      n += 1;
    }
  }
  const double fx = (n * sau - sa * su) / std::max(1e-12, n * saa - sa * sa);
  const double cx = (su - fx * sa) / std::max(1.0, n);
  const double fy = (n * sbv - sb * sv) / std::max(1e-12, n * sbb - sb * sb);
  const double cy = (sv - fy * sb) / std::max(1.0, n);
  return [=](const Eigen::Vector3f& p) {
    // Any sign: some drivers' frames look along -z.
    const double z = std::abs(p.z()) < 1e-6f ? std::copysign(1e-6, p.z()) : p.z();
    return cv::Point2f(static_cast<float>(fx * p.x() / z + cx),
                       static_cast<float>(fy * p.y() / z + cy));
  };
}

// Draws one object and returns the rectangle its box covers.
cv::Rect DrawObject(cv::Mat& image, const v1::SceneObject& object, const cv::Scalar& colour, int n,
                    const Project& project) {
  const v1::RecognizeResponse& r = object.recognition();
  const v1::Pose& pose = r.pose();
  const Eigen::Quaternionf q(
      static_cast<float>(pose.orientation().w()), static_cast<float>(pose.orientation().x()),
      static_cast<float>(pose.orientation().y()), static_cast<float>(pose.orientation().z()));
  const Eigen::Matrix3f axes = q.normalized().toRotationMatrix();
  const Eigen::Vector3f half = V(pose.size()) / 2, centre = V(pose.box_center());
  std::array<cv::Point2f, 8> corner;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3f s((i & 1) ? 1.f : -1.f, (i & 2) ? 1.f : -1.f, (i & 4) ? 1.f : -1.f);
    corner[static_cast<std::size_t>(i)] = project(centre + axes * s.cwiseProduct(half));
  }
  for (int i = 0; i < 8; ++i) {
    for (int bit : {1, 2, 4}) {
      if (!(i & bit)) {
        cv::line(image, corner[static_cast<std::size_t>(i)],
                 corner[static_cast<std::size_t>(i | bit)], colour, 2, cv::LINE_AA);
      }
    }
  }
  const Eigen::Vector3f origin = V(pose.position());
  const float length = std::max({half.x(), half.y(), half.z()});
  const std::array<cv::Scalar, 3> rgb = {cv::Scalar(0, 0, 255), cv::Scalar(0, 200, 0),
                                         cv::Scalar(255, 0, 0)};
  for (int k = 0; k < 3; ++k) {
    cv::arrowedLine(image, project(origin), project(origin + axes.col(k) * length),
                    rgb[static_cast<std::size_t>(k)], 2, cv::LINE_AA, 0, 0.15);
  }
  cv::Point2f top = corner[0];
  for (const auto& c : corner) {
    if (c.y < top.y) top = c;
  }
  char text[128];
  std::snprintf(text, sizeof text, "%d %s%s %.2f", n, r.category().c_str(), r.known() ? "" : "?",
                r.confidence());
  const cv::Point at(static_cast<int>(top.x), std::max(14, static_cast<int>(top.y) - 6));
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv::LINE_AA);
  std::vector<cv::Point2f> corners(corner.begin(), corner.end());
  return cv::boundingRect(corners) & cv::Rect(0, 0, image.cols, image.rows);
}

}  // namespace

std::optional<SceneFrame> ReadSceneFrame(const std::string& pcd_path, std::string* error) {
  SceneFrame frame;
  pcl::PCLPointCloud2 header;
  if (pcl::io::loadPCDFile(pcd_path, header) < 0) {
    *error = "cannot read " + pcd_path + " as a PCD file";
    return std::nullopt;
  }
  pcl::fromPCLPointCloud2(header, frame.cloud);
  for (const auto& f : header.fields)
    frame.colour = frame.colour || f.name == "rgb" || f.name == "rgba";
  return frame;
}

std::optional<ScenePicture> DrawScene(const SceneFrame& frame,
                                      const v1::RecognizeSceneResponse& scene, std::string* error) {
  const pcl::PointCloud<pcl::PointXYZRGB>& cloud = frame.cloud;
  const bool colour = frame.colour;
  if (cloud.size() != scene.scene_points()) {
    *error = "the frame has " + std::to_string(cloud.size()) + " points, the answer was for " +
             std::to_string(scene.scene_points());
    return std::nullopt;
  }
  cv::Mat image;
  Project project;
  std::function<cv::Point(std::uint32_t)> pixel;
  if (scene.organized()) {  // the camera's view
    image = cv::Mat(static_cast<int>(cloud.height), static_cast<int>(cloud.width), CV_8UC3,
                    cv::Scalar(0, 0, 0));
    for (std::uint32_t v = 0; v < cloud.height; ++v) {
      for (std::uint32_t u = 0; u < cloud.width; ++u) {
        const auto& p = cloud.at(u, v);
        if (!std::isfinite(p.z)) continue;
        const int g = static_cast<int>(std::clamp(255.0f - 120.0f * p.z, 40.0f, 220.0f));
        image.at<cv::Vec3b>(static_cast<int>(v), static_cast<int>(u)) =
            colour ? cv::Vec3b(p.b, p.g, p.r) * 0.6 : cv::Vec3b(g, g, g);
      }
    }
    project = FitPinhole(cloud);
    pixel = [w = cloud.width](std::uint32_t i) {
      return cv::Point(static_cast<int>(i % w), static_cast<int>(i / w));
    };
  } else {  // from above the table: the plane's normal points at the viewer
    const Eigen::Vector3f n =
        Eigen::Vector3f(scene.plane().a(), scene.plane().b(), scene.plane().c()).normalized();
    Eigen::Vector3f e1 = Eigen::Vector3f::UnitX() - n * n.x();
    if (e1.norm() < 1e-3f) e1 = Eigen::Vector3f::UnitY() - n * n.y();
    e1.normalize();
    const Eigen::Vector3f e2 = n.cross(e1);
    float lo1 = 1e30f, hi1 = -1e30f, lo2 = 1e30f, hi2 = -1e30f;
    for (const auto& p : cloud) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
      const Eigen::Vector3f q = p.getVector3fMap();
      lo1 = std::min(lo1, q.dot(e1)), hi1 = std::max(hi1, q.dot(e1));
      lo2 = std::min(lo2, q.dot(e2)), hi2 = std::max(hi2, q.dot(e2));
    }
    const float scale = 760.0f / std::max({hi1 - lo1, hi2 - lo2, 1e-6f});
    image = cv::Mat(static_cast<int>((hi2 - lo2) * scale) + 40,
                    static_cast<int>((hi1 - lo1) * scale) + 40, CV_8UC3, cv::Scalar(0, 0, 0));
    project = [=](const Eigen::Vector3f& p) {
      return cv::Point2f(20 + (p.dot(e1) - lo1) * scale, 20 + (p.dot(e2) - lo2) * scale);
    };
    for (const auto& p : cloud) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
      const cv::Point2f at = project(p.getVector3fMap());
      image.at<cv::Vec3b>(static_cast<int>(at.y), static_cast<int>(at.x)) =
          colour ? cv::Vec3b(p.b, p.g, p.r) * 0.6 : cv::Vec3b(120, 120, 120);
    }
    pixel = [&cloud, project](std::uint32_t i) {
      const cv::Point2f at = project(cloud[i].getVector3fMap());
      return cv::Point(static_cast<int>(at.x), static_cast<int>(at.y));
    };
  }
  const cv::Rect inside(0, 0, image.cols, image.rows);
  for (int k = 0; k < scene.objects_size(); ++k) {
    const cv::Scalar& c = kPalette[static_cast<std::size_t>(k) % kPalette.size()];
    for (std::uint32_t i : scene.objects(k).indices()) {
      if (i >= cloud.size()) continue;
      const cv::Point at = pixel(i);
      if (!inside.contains(at)) continue;
      cv::Vec3b& px = image.at<cv::Vec3b>(at);
      for (int ch = 0; ch < 3; ++ch) {
        px[ch] = static_cast<std::uint8_t>((px[ch] + c[ch]) / 2);
      }
    }
  }
  ScenePicture picture;
  for (int k = 0; k < scene.objects_size(); ++k) {
    picture.boxes.push_back(DrawObject(image, scene.objects(k),
                                       kPalette[static_cast<std::size_t>(k) % kPalette.size()],
                                       k + 1, project));
  }
  picture.image = image;
  return picture;
}

namespace {

bool EndsWith(const std::string& path, const std::string& suffix) {
  if (path.size() < suffix.size()) return false;
  std::string end = path.substr(path.size() - suffix.size());
  std::transform(end.begin(), end.end(), end.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return end == suffix;
}

bool WritePng(const cv::Mat& bgr, const std::string& path, std::string* error) {
  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(bgr.cols);
  png.height = static_cast<png_uint_32>(bgr.rows);
  png.format = PNG_FORMAT_BGR;
  if (!png_image_write_to_file(&png, path.c_str(), 0, bgr.data,
                               static_cast<png_int_32>(bgr.step[0]), nullptr)) {
    *error = "cannot write " + path + ": " + png.message;
    return false;
  }
  return true;
}

// libjpeg reports an error by calling error_exit, which must not return: back to the setjmp.
struct JpegError {
  jpeg_error_mgr manager;
  std::jmp_buf back;
};

[[noreturn]] void JumpBack(j_common_ptr info) {
  std::longjmp(reinterpret_cast<JpegError*>(info->err)->back, 1);
}

// No C++ object with a destructor lives in this frame across the setjmp.
bool CompressJpeg(const cv::Mat& bgr, std::FILE* file, char* message) {
  jpeg_compress_struct jpeg;
  JpegError err;
  jpeg.err = jpeg_std_error(&err.manager);
  err.manager.error_exit = JumpBack;
  if (setjmp(err.back)) {
    err.manager.format_message(reinterpret_cast<j_common_ptr>(&jpeg), message);
    jpeg_destroy_compress(&jpeg);
    return false;
  }
  jpeg_create_compress(&jpeg);
  jpeg_stdio_dest(&jpeg, file);
  jpeg.image_width = static_cast<JDIMENSION>(bgr.cols);
  jpeg.image_height = static_cast<JDIMENSION>(bgr.rows);
  jpeg.input_components = 3;
  jpeg.in_color_space = JCS_EXT_BGR;  // libjpeg-turbo takes OpenCV's order as it is
  jpeg_set_defaults(&jpeg);
  jpeg_set_quality(&jpeg, 95, TRUE);  // OpenCV's default quality
  jpeg_start_compress(&jpeg, TRUE);
  while (jpeg.next_scanline < jpeg.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(bgr.ptr<JSAMPLE>(static_cast<int>(jpeg.next_scanline)));
    jpeg_write_scanlines(&jpeg, &row, 1);
  }
  jpeg_finish_compress(&jpeg);
  jpeg_destroy_compress(&jpeg);
  return true;
}

bool WriteJpeg(const cv::Mat& bgr, const std::string& path, std::string* error) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (!file) {
    *error = "cannot write " + path + ": " + std::strerror(errno);
    return false;
  }
  char message[JMSG_LENGTH_MAX] = {};
  const bool compressed = CompressJpeg(bgr, file, message);
  const bool closed = std::fclose(file) == 0;
  if (!compressed || !closed) {
    *error = "cannot write " + path + ": " + (compressed ? std::strerror(errno) : message);
    return false;
  }
  return true;
}

}  // namespace

// The picture is written with libpng and libjpeg, not OpenCV's imgcodecs: Debian's imgcodecs
// brings about 140 more shared libraries (GDAL, DICOM), 0.13 s of CPU at every start of the CLI
// (docs/results/build.md).
bool WritePicture(const cv::Mat& bgr, const std::string& path, std::string* error) {
  if (EndsWith(path, ".png")) return WritePng(bgr, path, error);
  if (EndsWith(path, ".jpg") || EndsWith(path, ".jpeg")) return WriteJpeg(bgr, path, error);
  *error = path + ": a picture is written as .png or .jpg (by its file name)";
  return false;
}

bool DrawSceneFile(const std::string& pcd_path, const v1::RecognizeSceneResponse& scene,
                   const std::string& png_path, std::string* error) {
  std::optional<SceneFrame> frame = ReadSceneFrame(pcd_path, error);
  if (!frame) return false;
  std::optional<ScenePicture> picture = DrawScene(*frame, scene, error);
  if (!picture) {
    *error = pcd_path + ": " + *error;
    return false;
  }
  return WritePicture(picture->image, png_path, error);
}

}  // namespace orthonet
