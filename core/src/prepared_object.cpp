#include "orthonet/core/prepared_object.h"

namespace orthonet {

StatusOr<PreparedObject> PrepareObject(PointCloud cloud, const ValidationLimits& limits) {
  if (Status s = ValidateCloud(cloud, limits); !s.ok()) return s;
  StatusOr<ReferenceFrame> frame = ComputeReferenceFrame(cloud);
  if (!frame.ok()) return frame.status();
  PreparedObject object;
  object.local = ToLocalPoints(cloud, *frame);
  object.frame = *frame;
  object.cloud = std::move(cloud);
  return object;
}

}  // namespace orthonet
