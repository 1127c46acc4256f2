// A frame uploaded by the page (a PCD file, or a depth image with its intrinsics and optional
// colour) as the daemon takes it, and as the scene picture draws it.
#pragma once

#include "httplib_include.h"

#include <optional>
#include <string>

#include "orthonet/v1/orthonet.pb.h"
#include "scene_picture/scene_picture.h"

namespace orthonet::console {

struct UploadedFrame {
  v1::PointCloud cloud;  // what RecognizeScene is sent
  // The frame point for point, for the picture: filled here for a depth image; a PCD file is
  // read for it only once the daemon has accepted the file (ReadPcdForPicture).
  std::optional<SceneFrame> picture;
  std::string pcd;  // a PCD upload's bytes
};

// The form's "frame" file with "kind" = "pcd" (the default) or "depth": a 16-bit one-channel
// PNG of millimetres with "fx", "fy", "cx", "cy" (pixels) and an optional "colour" image of the
// same size. Nullopt with `error` set (a message for the page) when the form is not one.
std::optional<UploadedFrame> ReadUploadedFrame(const httplib::Request& req, std::string* error);

// Any frame the daemon was sent (a stream's, GetStreamFrame) as the picture's points: a PCD file,
// xyz (+ rgb), a depth image (16UC1 or 32FC1, with its colour) or a PointCloud2 (FLOAT32 x y z,
// rgb or rgba). Nullopt with `error` set for one that cannot be drawn.
std::optional<SceneFrame> FrameOfCloud(const v1::PointCloud& cloud, std::string* error);

// A PCD upload's points for the picture, read through a private temporary file (PCL reads
// files); nullopt with `error` set when PCL cannot read it.
std::optional<SceneFrame> ReadPcdForPicture(const std::string& pcd, std::string* error);

}  // namespace orthonet::console
