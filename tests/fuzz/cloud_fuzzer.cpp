// Fuzzes what a PointCloud.xyz field and a label reach: the bytes become float triples (any bit
// pattern: NaN, Inf, denormals, huge values, duplicates) and go through validation, the reference
// frame, the three orthographic projections, the depth/density renderer and GOOD; the first bytes
// also serve as a category label for the label rules. Errors are fine; crashes are not.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <string>

#include "geometry/point_normals.h"
#include "orthonet/core/encoders/good_descriptor.h"
#include "orthonet/core/encoders/projection.h"
#include "orthonet/core/encoders/view_renderer.h"
#include "orthonet/core/geometry/prepared_object.h"
#include "orthonet/core/memory/category_label.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace orthonet;
  static const GoodEncoder good(GoodOptions{});
  (void)ValidateCategoryLabel(
      std::string(reinterpret_cast<const char*>(data), std::min<std::size_t>(size, 80)));
  const std::size_t n = size / 12;
  std::vector<float> xyz(n * 3);
  if (n) std::memcpy(xyz.data(), data, n * 12);
  PointCloud cloud = CloudFromXyz(xyz.data(), xyz.size());
  StatusOr<PreparedObject> object = PrepareObject(std::move(cloud), ValidationLimits{});
  if (!object.ok()) return 0;
  (void)good.Encode(*object);
  RenderOptions render;
  render.resolution = 32;
  constexpr ImageKind kKinds[] = {ImageKind::kDepth, ImageKind::kDensity, ImageKind::kOccupancy,
                                  ImageKind::kComposite, ImageKind::kShaded};
  render.kind = kKinds[size % std::size(kKinds)];
  std::vector<Eigen::Vector3f> normals;
  if (NeedsNormals(render.kind)) normals = EstimateNormals(object->local, render.normal_neighbours);
  const std::array<cv::Mat, 3> views =
      RenderViews(ProjectOrthographic(object->local, object->frame, normals), render);
  for (const cv::Mat& v : views) {
    if (v.rows != 32 || v.cols != 32) __builtin_trap();
  }
  return 0;
}
