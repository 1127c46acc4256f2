#include "orthonet/core/view_renderer.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

namespace orthonet {

const char* ImageKindName(ImageKind kind) {
  switch (kind) {
    case ImageKind::kDepth:
      return "depth";
    case ImageKind::kDensity:
      return "density";
    case ImageKind::kOccupancy:
      return "occupancy";
  }
  return "?";
}

StatusOr<ImageKind> ParseImageKind(const std::string& name) {
  for (ImageKind k : {ImageKind::kDepth, ImageKind::kDensity, ImageKind::kOccupancy}) {
    if (name == ImageKindName(k)) return k;
  }
  return InvalidArgument("unknown image kind '" + name + "' (use depth, density or occupancy)");
}

Status CheckMargin(float margin, const std::string& what) {
  if (margin >= 0.0f && margin <= kMaxMargin) return Status::Ok();
  std::ostringstream os;
  os << what << " must be between 0 and " << kMaxMargin
     << " (a fraction of the image side left blank on each side of the object), got " << margin;
  return InvalidArgument(os.str());
}

int MarginPixels(const RenderOptions& o) {
  return static_cast<int>(std::lround(std::clamp(o.margin, 0.0f, 0.5f) * o.resolution));
}

std::string DescribeRender(const RenderOptions& o) {
  std::ostringstream os;
  os << ImageKindName(o.kind) << "/px=" << o.resolution << "/splat=" << o.splat_radius
     << "/margin=" << o.margin << (o.invert ? "/inverted" : "")
     << (o.stretch_depth && o.kind == ImageKind::kDepth ? "/stretched" : "");
  return os.str();
}

std::array<cv::Mat, 3> RenderViews(const OrthographicViews& views, const RenderOptions& o) {
  const int n = o.resolution;
  const int margin = MarginPixels(o);
  const int radius = std::max(0, static_cast<int>(std::lround(o.splat_radius * n)));
  const float span = static_cast<float>(std::max(0, n - 1 - 2 * margin));
  // The disc as one run of pixels per row: half[dy + radius] is the largest |dx| with
  // dx^2 + dy^2 <= radius^2, so a point paints contiguous, clipped row spans (no per-pixel test).
  std::vector<int> half(static_cast<std::size_t>(2 * radius + 1));
  for (int dy = -radius; dy <= radius; ++dy) {
    int w = 0;
    while ((w + 1) * (w + 1) + dy * dy <= radius * radius) ++w;
    half[static_cast<std::size_t>(dy + radius)] = w;
  }
  const bool depth = o.kind == ImageKind::kDepth;
  std::array<cv::Mat, 3> out;
  for (int v = 0; v < 3; ++v) {
    // value: depth buffer (smaller = nearer) or a count.
    cv::Mat acc(n, n, CV_32F, cv::Scalar(depth ? 2.0f : 0.0f));
    for (const ProjectedPoint& p : views.views[v]) {
      // Image rows grow downwards; v grows upwards on the plane.
      const int cx = margin + static_cast<int>(std::lround(p.u * span));
      const int cy = margin + static_cast<int>(std::lround((1.0f - p.v) * span));
      for (int dy = -radius; dy <= radius; ++dy) {
        const int y = cy + dy;
        if (y < 0 || y >= n) continue;
        const int w = half[static_cast<std::size_t>(dy + radius)];
        const int x0 = std::max(cx - w, 0), x1 = std::min(cx + w, n - 1);
        float* row = acc.ptr<float>(y);
        if (depth) {
          for (int x = x0; x <= x1; ++x) row[x] = std::min(row[x], p.depth);
        } else {
          for (int x = x0; x <= x1; ++x) row[x] += 1.0f;
        }
      }
    }
    cv::Mat img(n, n, CV_8U);
    float depth_lo = 0, depth_scale = 1;  // depth -> [0, 1]
    if (depth && o.stretch_depth) {
      float lo = 1, hi = 0;
      for (int y = 0; y < n; ++y) {
        const float* a = acc.ptr<float>(y);
        for (int x = 0; x < n; ++x) {
          if (a[x] <= 1.0f) {
            lo = std::min(lo, a[x]);
            hi = std::max(hi, a[x]);
          }
        }
      }
      if (hi > lo) {
        depth_lo = lo;
        depth_scale = 1.0f / (hi - lo);
      }
    }
    // 0 = background, 1 = strongest; then inverted if asked and scaled to a grey level.
    auto grey = [&](float value) {
      if (o.invert) value = 1.0f - value;
      return static_cast<std::uint8_t>(std::lround(value * 255.0f));
    };
    float max_count = 1;
    if (o.kind == ImageKind::kDensity) {
      double mx = 0;
      cv::minMaxLoc(acc, nullptr, &mx);
      max_count = static_cast<float>(std::max(1.0, mx));
    }
    auto density = [&](float count) {
      return count > 0 ? 0.25f + 0.75f * std::log1p(count) / std::log1p(max_count) : 0.0f;
    };
    // Counts are whole numbers: one log per distinct count instead of one per pixel.
    std::vector<std::uint8_t> by_count;
    if (o.kind == ImageKind::kDensity && max_count <= 65536) {
      by_count.resize(static_cast<std::size_t>(max_count) + 1);
      for (std::size_t c = 0; c < by_count.size(); ++c) {
        by_count[c] = grey(density(static_cast<float>(c)));
      }
    }
    for (int y = 0; y < n; ++y) {
      const float* a = acc.ptr<float>(y);
      std::uint8_t* px = img.ptr<std::uint8_t>(y);
      for (int x = 0; x < n; ++x) {
        switch (o.kind) {
          case ImageKind::kDepth:
            // Near faces bright; the far end of the object stays visibly above the background.
            px[x] = grey(a[x] <= 1.0f ? 1.0f - 0.75f * std::clamp((a[x] - depth_lo) * depth_scale,
                                                                  0.0f, 1.0f)
                                      : 0.0f);
            break;
          case ImageKind::kDensity:
            px[x] =
                by_count.empty() ? grey(density(a[x])) : by_count[static_cast<std::size_t>(a[x])];
            break;
          case ImageKind::kOccupancy:
            px[x] = grey(a[x] > 0 ? 1.0f : 0.0f);
            break;
        }
      }
    }
    out[v] = img;
  }
  return out;
}

}  // namespace orthonet
