// Translation between the wire types (orthonet.v1) and core's types.
#pragma once

#include "orthonet/core/geometry/cloud.h"
#include "orthonet/core/geometry/reference_frame.h"
#include "orthonet/core/scenes/scene_segmentation.h"
#include "orthonet/core/status.h"
#include "orthonet/v1/orthonet.pb.h"

namespace orthonet {

// Decodes a PointCloud message (xyz + rgb, or pcd). Checks the message's own consistency; the
// geometry is checked later by ValidateCloud.
// `organized` (scenes): a depth image or organized PointCloud2 keeps its pixels, NaN where there
// is no depth (an organized PCD always does).
StatusOr<PointCloud> CloudFromProto(const v1::PointCloud& msg, bool organized = false);

void FillPose(const ReferenceFrame& frame, const std::string& frame_id, v1::Pose* pose);

// A request's scene options over the configured ones; INVALID_ARGUMENT for values out of range.
StatusOr<SceneOptions> SceneOptionsFromProto(const v1::SceneOptions& msg,
                                             const SceneOptions& configured);
void FillPlane(const Eigen::Vector4f& plane, v1::Plane* out);

}  // namespace orthonet
