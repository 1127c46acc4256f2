// The picture of what RecognizeScene found, so that a person sees at a glance what the robot saw:
// each object's points coloured, its box, its axes and its label, over the camera's view of an
// organized scene (or a view from above the table otherwise). `orthonet scene --image` writes
// it; the teaching console shows it and lets a person click an object's box.
#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "orthonet/v1/orthonet.pb.h"

namespace orthonet {

// A frame as sent, point for point (an organized cloud keeps its rows), and whether it had
// colour (else it is drawn in grey by depth).
struct SceneFrame {
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  bool colour = false;
};

struct ScenePicture {
  cv::Mat image;  // 8-bit BGR
  // Each object's box as drawn, in pixels of `image`, in the answer's order (for hit tests).
  std::vector<cv::Rect> boxes;
};

// A PCD file as a SceneFrame; nullopt with `error` set when it cannot be read.
std::optional<SceneFrame> ReadSceneFrame(const std::string& pcd_path, std::string* error);

// `scene` must have been asked with return_indices for the objects' points to be tinted. Nullopt
// with `error` set when the frame does not match the answer (another number of points).
std::optional<ScenePicture> DrawScene(const SceneFrame& frame,
                                      const v1::RecognizeSceneResponse& scene, std::string* error);

// A BGR picture as a PNG or JPEG file, chosen by `path`'s extension (.png, .jpg or .jpeg, any
// case). False with `error` set on failure or another extension.
bool WritePicture(const cv::Mat& bgr, const std::string& path, std::string* error);

// The CLI's: reads `pcd_path`, draws and writes the picture (WritePicture). False with `error` set
// on failure.
bool DrawSceneFile(const std::string& pcd_path, const v1::RecognizeSceneResponse& scene,
                   const std::string& png_path, std::string* error);

}  // namespace orthonet
