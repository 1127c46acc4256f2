#include "orthonet/core/encoders/view_renderer.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "geometry/point_normals.h"
#include "orthonet/core/status_macros.h"

namespace orthonet {

const char* ImageKindName(ImageKind kind) {
  switch (kind) {
    case ImageKind::kDepth:
      return "depth";
    case ImageKind::kDensity:
      return "density";
    case ImageKind::kOccupancy:
      return "occupancy";
    case ImageKind::kComposite:
      return "composite";
    case ImageKind::kShaded:
      return "shaded";
  }
  return "?";
}

StatusOr<ImageKind> ParseImageKind(const std::string& name) {
  for (ImageKind k : {ImageKind::kDepth, ImageKind::kDensity, ImageKind::kOccupancy,
                      ImageKind::kComposite, ImageKind::kShaded}) {
    if (name == ImageKindName(k)) return k;
  }
  return InvalidArgument("unknown image kind '" + name +
                         "' (use depth, density, occupancy, composite or shaded)");
}

Status CheckMargin(float margin, const std::string& what) {
  if (margin >= 0.0f && margin <= kMaxMargin) return Status::Ok();
  std::ostringstream os;
  os << what << " must be between 0 and " << kMaxMargin
     << " (a fraction of the image side left blank on each side of the object), got " << margin;
  return InvalidArgument(os.str());
}

Status CheckNormalNeighbours(int neighbours, const std::string& what) {
  if (neighbours >= kMinNormalNeighbours && neighbours <= kMaxNormalNeighbours) return Status::Ok();
  std::ostringstream os;
  os << what << " must be between " << kMinNormalNeighbours << " and " << kMaxNormalNeighbours
     << " (the nearest points whose spread gives each point's normal), got " << neighbours;
  return InvalidArgument(os.str());
}

int MarginPixels(const RenderOptions& o) {
  return static_cast<int>(std::lround(std::clamp(o.margin, 0.0f, 0.5f) * o.resolution));
}

namespace {

// Kinds whose images draw depth, the ones that stretch_depth changes.
bool DrawsDepth(ImageKind kind) {
  return kind == ImageKind::kDepth || kind == ImageKind::kComposite;
}

}  // namespace

bool NeedsNormals(ImageKind kind) { return kind == ImageKind::kShaded; }

std::string DescribeRender(const RenderOptions& o) {
  std::ostringstream os;
  os << ImageKindName(o.kind) << "/px=" << o.resolution << "/splat=" << o.splat_radius
     << "/margin=" << o.margin << (o.invert ? "/inverted" : "")
     << (o.stretch_depth && DrawsDepth(o.kind) ? "/stretched" : "");
  if (NeedsNormals(o.kind)) os << "/normals=" << o.normal_neighbours;
  return os.str();
}

namespace {

// What the splatted points leave in one view's pixels: the nearest and the farthest depth seen
// (kNearBackground / kFarBackground, below, where no point fell), the nearest point's shade and the
// number of points. Only the buffers a kind reads are filled.
struct ViewBuffers {
  cv::Mat near, far, shade, count;
};

// The depth buffers' backgrounds, and whether a pixel holds a point. Depths are measured from the
// box face in float and stray a hair outside [0, 1] (the face's own points sit at about -1e-8), so
// a pixel is told from the background by the buffer's sentinel, not by the range: the nearest
// buffer takes anything up to 1 (its background is 2), the farthest anything above -0.5 (its
// background is -1).
constexpr float kNearBackground = 2.0f, kFarBackground = -1.0f;
bool NearSeen(float depth) { return depth <= 1.0f; }
bool FarSeen(float depth) { return depth > -0.5f; }
static_assert(kNearBackground > 1.0f && kFarBackground < -0.5f,
              "a background must never look seen");

struct Buffers {
  bool nearest = false, farthest = false, shades = false, counts = false;
};

Buffers BuffersOf(ImageKind kind) {
  Buffers b;
  b.shades = kind == ImageKind::kShaded;
  b.nearest = DrawsDepth(kind) || b.shades;  // the shade is the nearest point's
  b.farthest = kind == ImageKind::kComposite;
  b.counts =
      kind == ImageKind::kDensity || kind == ImageKind::kOccupancy || kind == ImageKind::kComposite;
  return b;
}

ViewBuffers Splat(const std::vector<ProjectedPoint>& points, const RenderOptions& o,
                  const Buffers& want) {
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
  ViewBuffers b;
  if (want.nearest) b.near = cv::Mat(n, n, CV_32F, cv::Scalar(kNearBackground));
  if (want.farthest) b.far = cv::Mat(n, n, CV_32F, cv::Scalar(kFarBackground));
  if (want.shades) b.shade = cv::Mat(n, n, CV_32F, cv::Scalar(0.0f));
  if (want.counts) b.count = cv::Mat(n, n, CV_32F, cv::Scalar(0.0f));
  for (const ProjectedPoint& p : points) {
    // Image rows grow downwards; v grows upwards on the plane.
    const int cx = margin + static_cast<int>(std::lround(p.u * span));
    const int cy = margin + static_cast<int>(std::lround((1.0f - p.v) * span));
    for (int dy = -radius; dy <= radius; ++dy) {
      const int y = cy + dy;
      if (y < 0 || y >= n) continue;
      const int w = half[static_cast<std::size_t>(dy + radius)];
      const int x0 = std::max(cx - w, 0), x1 = std::min(cx + w, n - 1);
      if (want.shades) {
        float* nr = b.near.ptr<float>(y);
        float* sh = b.shade.ptr<float>(y);
        for (int x = x0; x <= x1; ++x) {
          if (p.depth < nr[x]) {
            nr[x] = p.depth;
            sh[x] = p.shade;
          }
        }
      } else if (want.nearest) {
        float* nr = b.near.ptr<float>(y);
        for (int x = x0; x <= x1; ++x) nr[x] = std::min(nr[x], p.depth);
      }
      if (want.farthest) {
        float* fr = b.far.ptr<float>(y);
        for (int x = x0; x <= x1; ++x) fr[x] = std::max(fr[x], p.depth);
      }
      if (want.counts) {
        float* c = b.count.ptr<float>(y);
        for (int x = x0; x <= x1; ++x) c[x] += 1.0f;
      }
    }
  }
  return b;
}

// 0 = background, 1 = strongest; then inverted if asked and scaled to a grey level.
std::uint8_t Grey(float value, bool invert) {
  if (invert) value = 1.0f - value;
  return static_cast<std::uint8_t>(std::lround(value * 255.0f));
}

// Depth image of the nearest (`nearest`) or the farthest depth buffer: near faces bright, and the
// far end of the object stays visibly above the background.
cv::Mat DepthPicture(const cv::Mat& depth, const RenderOptions& o, bool nearest) {
  auto seen = [nearest](float a) { return nearest ? NearSeen(a) : FarSeen(a); };
  const int n = depth.rows;
  float lo = 0, scale = 1;  // depth -> [0, 1]
  if (o.stretch_depth) {
    float seen_lo = 1, seen_hi = 0;
    for (int y = 0; y < n; ++y) {
      const float* a = depth.ptr<float>(y);
      for (int x = 0; x < n; ++x) {
        if (seen(a[x])) {
          seen_lo = std::min(seen_lo, a[x]);
          seen_hi = std::max(seen_hi, a[x]);
        }
      }
    }
    if (seen_hi > seen_lo) {
      lo = seen_lo;
      scale = 1.0f / (seen_hi - seen_lo);
    }
  }
  cv::Mat img(n, n, CV_8U);
  for (int y = 0; y < n; ++y) {
    const float* a = depth.ptr<float>(y);
    std::uint8_t* px = img.ptr<std::uint8_t>(y);
    for (int x = 0; x < n; ++x) {
      px[x] = Grey(seen(a[x]) ? 1.0f - 0.75f * std::clamp((a[x] - lo) * scale, 0.0f, 1.0f) : 0.0f,
                   o.invert);
    }
  }
  return img;
}

// Density image: log of the count against the view's largest count, any point at least a quarter.
cv::Mat DensityImage(const cv::Mat& count, const RenderOptions& o) {
  const int n = count.rows;
  double mx = 0;
  cv::minMaxLoc(count, nullptr, &mx);
  const float max_count = static_cast<float>(std::max(1.0, mx));
  auto density = [&](float c) {
    return c > 0 ? 0.25f + 0.75f * std::log1p(c) / std::log1p(max_count) : 0.0f;
  };
  // Counts are whole numbers: one log per distinct count instead of one per pixel.
  std::vector<std::uint8_t> by_count;
  if (max_count <= 65536) {
    by_count.resize(static_cast<std::size_t>(max_count) + 1);
    for (std::size_t c = 0; c < by_count.size(); ++c) {
      by_count[c] = Grey(density(static_cast<float>(c)), o.invert);
    }
  }
  cv::Mat img(n, n, CV_8U);
  for (int y = 0; y < n; ++y) {
    const float* a = count.ptr<float>(y);
    std::uint8_t* px = img.ptr<std::uint8_t>(y);
    for (int x = 0; x < n; ++x) {
      px[x] = by_count.empty() ? Grey(density(a[x]), o.invert)
                               : by_count[static_cast<std::size_t>(a[x])];
    }
  }
  return img;
}

// Shaded image: the nearest point's shade where any point fell, the surface that faces the
// observer strongest, and any point at least a quarter (as density's single point).
cv::Mat ShadedImage(const cv::Mat& nearest, const cv::Mat& shade, const RenderOptions& o) {
  const int n = nearest.rows;
  cv::Mat img(n, n, CV_8U);
  for (int y = 0; y < n; ++y) {
    const float* d = nearest.ptr<float>(y);
    const float* a = shade.ptr<float>(y);
    std::uint8_t* px = img.ptr<std::uint8_t>(y);
    for (int x = 0; x < n; ++x)
      px[x] = Grey(NearSeen(d[x]) ? 0.25f + 0.75f * a[x] : 0.0f, o.invert);
  }
  return img;
}

cv::Mat OccupancyImage(const cv::Mat& count, const RenderOptions& o) {
  const int n = count.rows;
  cv::Mat img(n, n, CV_8U);
  for (int y = 0; y < n; ++y) {
    const float* a = count.ptr<float>(y);
    std::uint8_t* px = img.ptr<std::uint8_t>(y);
    for (int x = 0; x < n; ++x) px[x] = Grey(a[x] > 0 ? 1.0f : 0.0f, o.invert);
  }
  return img;
}

}  // namespace

std::array<cv::Mat, 3> RenderViews(const OrthographicViews& views, const RenderOptions& o) {
  const Buffers want = BuffersOf(o.kind);
  std::array<cv::Mat, 3> out;
  for (int v = 0; v < 3; ++v) {
    const ViewBuffers b = Splat(views.views[v], o, want);
    switch (o.kind) {
      case ImageKind::kDepth:
        out[v] = DepthPicture(b.near, o, /*nearest=*/true);
        break;
      case ImageKind::kDensity:
        out[v] = DensityImage(b.count, o);
        break;
      case ImageKind::kOccupancy:
        out[v] = OccupancyImage(b.count, o);
        break;
      case ImageKind::kShaded:
        out[v] = ShadedImage(b.near, b.shade, o);
        break;
      case ImageKind::kComposite: {
        // OpenCV's channel order is B, G, R: red = density, green = nearest depth, blue =
        // farthest depth (so thickness along the view shows as a difference of two channels).
        cv::Mat far = DepthPicture(b.far, o, /*nearest=*/false);
        cv::Mat nearest = DepthPicture(b.near, o, /*nearest=*/true);
        cv::merge(std::vector<cv::Mat>{far, nearest, DensityImage(b.count, o)}, out[v]);
        break;
      }
    }
  }
  return out;
}

Status RenderOptions::Validate() const {
  if (resolution < 16 || resolution > 1024) {
    return InvalidArgument("cnn_input (the CNN's input size) must be between 16 and 1024 pixels");
  }
  if (!(std::isfinite(splat_radius) && splat_radius >= 0 && splat_radius <= 0.5f)) {
    return InvalidArgument("cnn_splat must be between 0 and 0.5 (a fraction of the image side)");
  }
  ORTHONET_RETURN_IF_ERROR(CheckMargin(margin, "cnn_margin"));
  return CheckNormalNeighbours(normal_neighbours, "cnn_normal_neighbours");
}

std::array<cv::Mat, 3> RenderObject(const PreparedObject& object, const RenderOptions& options) {
  if (!NeedsNormals(options.kind))
    return RenderViews(ProjectOrthographic(object.local, object.frame), options);
  const std::vector<Eigen::Vector3f> normals =
      EstimateNormals(object.local, options.normal_neighbours);
  return RenderViews(ProjectOrthographic(object.local, object.frame, normals), options);
}

}  // namespace orthonet
