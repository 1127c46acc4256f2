// Translation between the wire types (orthonet.v1) and core's types.
#pragma once

#include "orthonet/core/cloud.h"
#include "orthonet/core/reference_frame.h"
#include "orthonet/core/status.h"
#include "orthonet/v1/orthonet.pb.h"

namespace orthonet {

// Decodes a PointCloud message (xyz + rgb, or pcd). Checks the message's own consistency; the
// geometry is checked later by ValidateCloud.
StatusOr<PointCloud> CloudFromProto(const v1::PointCloud& msg);

void FillPose(const ReferenceFrame& frame, const std::string& frame_id, v1::Pose* pose);

}  // namespace orthonet
