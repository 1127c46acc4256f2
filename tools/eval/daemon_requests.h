// Core types as the messages the evaluation sends a live daemon: a cloud as PointCloud.xyz, and a
// camera stream made from one labelled frame as a moving camera would send it (the frame's points
// in camera k's coordinates, the original camera being the fixed frame, as an organized
// PointCloud2, and the camera's pose as RecognizeSceneRequest.world_from_camera). For
// orthonet-eval's tracks and scene-track modes and the tracks tests.
#pragma once

#include <Eigen/Geometry>

#include <optional>
#include <random>
#include <vector>

#include "orthonet/core/geometry/cloud.h"
#include "orthonet/v1/orthonet.pb.h"

namespace orthonet {

// The points as xyz (no colour), with `up` as PointCloud.up when given.
v1::PointCloud CloudToProto(const PointCloud& cloud,
                            const std::optional<Eigen::Vector3d>& up = std::nullopt);

// The organized frame as seen from `camera_from_world`, NaN where there is no point or
// `hidden` says so (empty: none), each point moved along its ray by Gaussian noise of sigma
// `noise` (metres; 0: none) drawn from `rng`. The pixel grid stays the original camera's.
v1::PointCloud MovedFrame(const PointCloud& frame, const Eigen::Isometry3d& camera_from_world,
                          const std::vector<bool>& hidden = {}, double noise = 0,
                          std::mt19937_64* rng = nullptr);

// `pose` as a Transform (translation and unit quaternion).
void SetTransform(const Eigen::Isometry3d& pose, v1::Transform* out);

}  // namespace orthonet
