// The object as its camera saw it in colour: the coloured points projected along the camera's
// line of sight to the object (the cloud is in the camera's frame, camera at the origin, optical
// axes: x right, y down), each a small disc, the nearest to the camera winning a pixel, on a white
// background. For a depth image with colour this is its colour crop behind the mask; it is what
// an ImageNet CNN knows how to describe (a ball's panels, an apple's skin).
#pragma once

#include <opencv2/core.hpp>

#include "orthonet/core/geometry/cloud.h"

namespace orthonet {

// A side x side 8-bit BGR image; empty when the cloud has no colour. `margin`: blank border on
// each side, a fraction of the side (as RenderOptions::margin).
cv::Mat RenderColourView(const PointCloud& cloud, int side, float margin);

}  // namespace orthonet
