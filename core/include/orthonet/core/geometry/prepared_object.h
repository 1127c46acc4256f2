// PreparedObject: a validated cloud with its reference frame and object-frame points, computed once
// per view and shared by the encoder, the pose and the stored raw view.
#pragma once

#include <memory>
#include <vector>

#include "orthonet/core/geometry/cloud.h"
#include "orthonet/core/geometry/object_cleanup.h"
#include "orthonet/core/geometry/reference_frame.h"
#include "orthonet/core/geometry/validation.h"

namespace orthonet {

struct PreparedObject {
  PointCloud cloud;  // the points the frame was computed from: cleaned, when cleanup ran
  ReferenceFrame frame;
  std::vector<Eigen::Vector3f> local;  // points in the object frame
  // The cloud as it was received, when cleanup changed it (null: `cloud` is as received). Views
  // are stored as received, so that --reencode can clean them again with other settings.
  std::shared_ptr<const PointCloud> received;

  const PointCloud& as_received() const { return received ? *received : cloud; }
};

// Validates the cloud, cleans it (CleanObjectCloud; default options: none) and computes its
// frame (principal axes, or upright about the cloud's own `up` when it has one, else about
// `frame.up` when that is set). The validation limits apply to the cloud as received.
StatusOr<PreparedObject> PrepareObject(PointCloud cloud, const ValidationLimits& limits,
                                       const CleanupOptions& cleanup = {},
                                       const FrameOptions& frame = {});

// The same object in one of the other three right-handed frames with the same principal axes:
// X and/or Y negated, Z = X x Y. Used to store views under every sign choice, so that a query
// whose sign step went the other way still finds its match. `mirror` also negates Z: the
// object's mirror image (a left-handed frame), for objects that come in both hands.
PreparedObject WithFlippedAxes(const PreparedObject& object, bool flip_x, bool flip_y,
                               bool mirror = false);

// The same object in the right-handed frame whose first two axes trade places (X' = Y, Y' = X,
// Z' = -Z): the frame PCA gives when the two largest eigenvalues are close enough for noise to
// swap their order (square tables, cubic night stands).
PreparedObject WithSwappedAxes(const PreparedObject& object);

// The same object in the frame turned by `quarters` quarter turns about Z (X' = Y, Y' = -X for
// one): the other frames an upright frame could have given when X's direction or the order of
// the two horizontal spreads is a near tie (round tables, square stools).
PreparedObject WithQuarterTurns(const PreparedObject& object, int quarters);

}  // namespace orthonet
