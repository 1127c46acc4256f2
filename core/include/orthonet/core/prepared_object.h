// PreparedObject: a validated cloud with its reference frame and object-frame points, computed once
// per view and shared by the encoder, the pose and the stored raw view.
#pragma once

#include <vector>

#include "orthonet/core/cloud.h"
#include "orthonet/core/reference_frame.h"
#include "orthonet/core/validation.h"

namespace orthonet {

struct PreparedObject {
  PointCloud cloud;
  ReferenceFrame frame;
  std::vector<Eigen::Vector3f> local;  // points in the object frame
};

// Validates the cloud and computes its frame.
StatusOr<PreparedObject> PrepareObject(PointCloud cloud, const ValidationLimits& limits);

}  // namespace orthonet
