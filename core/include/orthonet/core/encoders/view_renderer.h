// Renders the three orthographic projections as 8-bit images for a CNN. The shared clouds are
// sparse (1,024 points over 150 x 150 pixels), so each point is splatted as a disc, and the
// nearest point wins a pixel (z-buffer), as a depth camera looking at the plane would see it.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <string>

#include "orthonet/core/encoders/projection.h"
#include "orthonet/core/geometry/prepared_object.h"
#include "orthonet/core/status.h"

namespace orthonet {

enum class ImageKind {
  kDepth,      // nearest point's distance to the plane: near = bright
  kDensity,    // number of points per pixel (log-scaled)
  kOccupancy,  // 1 where any point falls
  kComposite,  // three channels: density (red), nearest depth (green), farthest depth (blue)
  kShaded,  // the nearest point's |cos| between surface normal and view direction (needs normals)
};
// Whether the kind reads point normals (ProjectOrthographic's `normals`).
bool NeedsNormals(ImageKind kind);
const char* ImageKindName(ImageKind kind);
StatusOr<ImageKind> ParseImageKind(const std::string& name);

struct RenderOptions {
  int resolution = 150;  // square image side, pixels
  ImageKind kind = ImageKind::kDepth;
  float splat_radius = 0.03f;  // disc radius as a fraction of the image side
  bool invert = true;          // white background, object dark (like a drawing)
  // Blank border on each side of the object, as a fraction of the image side: the object spans
  // the middle 1 - 2 * margin. ImageNet features describe an object better when it sits inside
  // the frame than when it touches the border (ModelNet10: docs/results/modelnet10.md).
  float margin = 0.24f;
  // Depth images: spread the visible depths of each view over the full grey range (nearest
  // visible pixel = brightest, farthest = dimmest) instead of measuring them against the box side.
  bool stretch_depth = false;
  // Shaded images: the points whose spread gives each point's normal (EstimateNormals). The best
  // of 16, 32 and 64 on ModelNet10 by leave-one-out (docs/results/modelnet10.md).
  int normal_neighbours = 64;

  // OK when every field is in its range; else INVALID_ARGUMENT naming the setting (as orthonetd
  // calls it) and what it accepts.
  Status Validate() const;
};

// One 8-bit image per view, indexed by ViewPlane: one channel, three (BGR) for kComposite.
std::array<cv::Mat, 3> RenderViews(const OrthographicViews& views, const RenderOptions& options);
// A prepared object's three views: its points projected in its own frame (with normals where the
// kind needs them) and rendered as RenderViews does. What the CNN sees of the object.
std::array<cv::Mat, 3> RenderObject(const PreparedObject& object, const RenderOptions& options);

// The widest RenderOptions::margin accepted: the object keeps at least a fifth of the side.
inline constexpr float kMaxMargin = 0.4f;
// OK for a margin in [0, kMaxMargin]; otherwise says what is accepted, naming the setting `what`.
Status CheckMargin(float margin, const std::string& what = "image margin");

// The accepted RenderOptions::normal_neighbours: a normal needs 3 points, a cloud rarely holds more
// than a thousand around one point. OK inside; otherwise says what is accepted, naming `what`.
inline constexpr int kMinNormalNeighbours = 3, kMaxNormalNeighbours = 1024;
Status CheckNormalNeighbours(int neighbours, const std::string& what = "normal neighbours");

// The border of RenderOptions::margin in whole pixels (what RenderViews leaves blank).
int MarginPixels(const RenderOptions& options);

// Short text naming every rendering parameter (part of the encoder fingerprint).
std::string DescribeRender(const RenderOptions& options);

}  // namespace orthonet
