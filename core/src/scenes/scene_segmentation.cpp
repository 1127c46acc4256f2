#include "orthonet/core/scenes/scene_segmentation.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/filters/project_inliers.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/euclidean_cluster_comparator.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/extract_polygonal_prism_data.h>
#include <pcl/segmentation/organized_connected_component_segmentation.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <pcl/surface/convex_hull.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace orthonet {
namespace {

using Clock = std::chrono::steady_clock;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::string Str(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// The scene as PCL points, organized when it is (NaNs in place), with the points outside the
// region of interest made NaN too; `finite` gets the indices of the others.
Cloud::Ptr ToPcl(const PointCloud& scene, const SceneOptions& o, pcl::Indices& finite) {
  auto cloud = std::make_shared<Cloud>();
  cloud->resize(scene.size());
  if (scene.organized()) {
    cloud->width = scene.width;
    cloud->height = scene.height;
  }
  cloud->is_dense = false;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  finite.reserve(scene.size());
  for (std::size_t i = 0; i < scene.size(); ++i) {
    const Eigen::Vector3f& p = scene.points[i];
    bool keep = p.allFinite();
    if (keep && o.roi_min) keep = (p.array() >= o.roi_min->array()).all();
    if (keep && o.roi_max) keep = (p.array() <= o.roi_max->array()).all();
    (*cloud)[i] = keep ? pcl::PointXYZ(p.x(), p.y(), p.z()) : pcl::PointXYZ(nan, nan, nan);
    if (keep) finite.push_back(static_cast<int>(i));
  }
  return cloud;
}

// Unit normal, pointing to `toward` (the camera); d then is the camera's height above the plane.
Eigen::Vector4f Oriented(Eigen::Vector4f plane, const Eigen::Vector3f& toward) {
  const float n = plane.head<3>().norm();
  if (n > 0) plane /= n;
  if (plane.head<3>().dot(toward) + plane[3] < 0) plane = -plane;
  return plane;
}

struct Fitted {
  Eigen::Vector4f plane;
  Cloud::Ptr grid;       // the voxel grid the plane was fitted on
  pcl::Indices inliers;  // of grid
};

// The support plane on a voxel grid of the finite points: the given one with its inliers, else
// RANSAC's dominant plane (not searched for when the caller gave it).
Fitted FitPlane(const Cloud::Ptr& cloud, const pcl::Indices& finite, const SceneOptions& o) {
  Fitted f;
  f.grid = std::make_shared<Cloud>();
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(cloud);
  grid.setIndices(std::make_shared<pcl::Indices>(finite));
  grid.setLeafSize(o.plane_voxel, o.plane_voxel, o.plane_voxel);
  grid.filter(*f.grid);
  f.plane.setZero();
  if (o.plane) {
    f.plane = *o.plane / o.plane->head<3>().norm();
    // A loop, not pcl::SampleConsensusModelPlane: its inline destructor frees with our C++20
    // operator delete what PCL's C++14 build allocated with Eigen's (ASan: alloc-dealloc
    // mismatch).
    for (std::size_t i = 0; i < f.grid->size(); ++i) {
      const float h = f.plane.head<3>().dot((*f.grid)[i].getVector3fMap()) + f.plane[3];
      if (std::abs(h) <= o.plane_distance) f.inliers.push_back(static_cast<int>(i));
    }
    return f;
  }
  if (f.grid->size() < 3) return f;
  pcl::SACSegmentation<pcl::PointXYZ> sac;
  sac.setOptimizeCoefficients(true);
  sac.setModelType(pcl::SACMODEL_PLANE);
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setDistanceThreshold(o.plane_distance);
  sac.setMaxIterations(static_cast<int>(o.plane_iterations));
  sac.setInputCloud(f.grid);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  sac.segment(inliers, coefficients);
  if (coefficients.values.size() != 4) return f;
  f.plane = Oriented(Eigen::Vector4f(coefficients.values[0], coefficients.values[1],
                                     coefficients.values[2], coefficients.values[3]),
                     Eigen::Vector3f::Zero());
  f.inliers = std::move(inliers.indices);
  return f;
}

// The convex hull of the plane's inliers, projected onto it.
Cloud::Ptr TableHull(const Cloud::Ptr& grid, const pcl::Indices& inliers,
                     const Eigen::Vector4f& plane) {
  auto coefficients = std::make_shared<pcl::ModelCoefficients>();
  coefficients->values = {plane[0], plane[1], plane[2], plane[3]};
  pcl::ProjectInliers<pcl::PointXYZ> project;
  project.setModelType(pcl::SACMODEL_PLANE);
  project.setInputCloud(grid);
  project.setIndices(std::make_shared<pcl::Indices>(inliers));
  project.setModelCoefficients(coefficients);
  auto flat = std::make_shared<Cloud>();
  project.filter(*flat);
  auto hull = std::make_shared<Cloud>();
  pcl::ConvexHull<pcl::PointXYZ> chull;
  chull.setDimension(2);
  chull.setInputCloud(flat);
  chull.reconstruct(*hull);
  return hull;
}

// Points between min_height and max_height above the plane, inside the hull. The prism's own
// plane (fitted to the hull) faces the viewpoint; it is placed on the objects' side of ours.
pcl::Indices AbovePlane(const Cloud::Ptr& cloud, const pcl::Indices& finite, const Cloud::Ptr& hull,
                        const Eigen::Vector4f& plane, const SceneOptions& o) {
  pcl::ExtractPolygonalPrismData<pcl::PointXYZ> prism;
  prism.setInputCloud(cloud);
  prism.setIndices(std::make_shared<pcl::Indices>(finite));
  prism.setInputPlanarHull(hull);
  prism.setHeightLimits(o.min_height, o.max_height);
  // A viewpoint on the objects' side: one metre along the normal from the hull's first point.
  const Eigen::Vector3f vp = (*hull)[0].getVector3fMap() + plane.head<3>();
  prism.setViewPoint(vp.x(), vp.y(), vp.z());
  pcl::PointIndices above;
  prism.segment(above);
  return above.indices;
}

std::vector<pcl::PointIndices> OrganizedClusters(const Cloud& cloud, const pcl::Indices& above,
                                                 float tolerance) {
  // Only the points above the table take part: the others become NaN, which the connected
  // components skip.
  auto only = std::make_shared<Cloud>();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  only->resize(cloud.size(), pcl::PointXYZ(nan, nan, nan));
  only->width = cloud.width;
  only->height = cloud.height;
  only->is_dense = false;
  for (int i : above) (*only)[static_cast<std::size_t>(i)] = cloud[static_cast<std::size_t>(i)];
  auto comparator = std::make_shared<pcl::EuclideanClusterComparator<pcl::PointXYZ, pcl::Label>>();
  comparator->setInputCloud(only);
  comparator->setDistanceThreshold(tolerance, true);
  pcl::OrganizedConnectedComponentSegmentation<pcl::PointXYZ, pcl::Label> components(comparator);
  components.setInputCloud(only);
  pcl::PointCloud<pcl::Label> labels;
  std::vector<pcl::PointIndices> clusters;
  components.segment(labels, clusters);
  clusters.erase(std::remove_if(clusters.begin(), clusters.end(),
                                [](const pcl::PointIndices& c) { return c.indices.empty(); }),
                 clusters.end());
  return clusters;
}

// An object behind another one is seen as two or more parts, left and right of the one in front;
// a bowl, as its front and back walls once its floor (lower than min_height) is cut with the
// table. Parts are merged when they are one object's: their tops at the same height above the
// table, at most max_gap apart, and the pixels on the image line between their nearest points
// mostly those of something nearer the camera (the occluder), without depth (its shadow) or
// above the table yet below min_height (a floor).
void MergeOccludedParts(const Cloud& cloud, const Eigen::Vector4f& plane, float max_gap,
                        float min_height, std::vector<pcl::PointIndices>& clusters) {
  constexpr std::size_t kMaxParts = 32, kMinPartPoints = 50, kSamples = 150;
  constexpr float kSameTop = 0.03f, kNearer = 0.02f, kShadowGap = 0.05f;
  const float kFloor = min_height / 2;
  std::sort(clusters.begin(), clusters.end(),
            [](const auto& a, const auto& b) { return a.indices.size() > b.indices.size(); });
  std::size_t parts = 0;
  while (parts < std::min(clusters.size(), kMaxParts) &&
         clusters[parts].indices.size() >= kMinPartPoints) {
    ++parts;
  }
  if (parts < 2) return;
  const int width = static_cast<int>(cloud.width), height = static_cast<int>(cloud.height);
  std::vector<int> owner(cloud.size(), -1);
  std::vector<float> top(parts, -std::numeric_limits<float>::max());
  std::vector<std::vector<int>> sample(parts);
  for (std::size_t k = 0; k < parts; ++k) {
    const pcl::Indices& idx = clusters[k].indices;
    for (int i : idx) {
      owner[static_cast<std::size_t>(i)] = static_cast<int>(k);
      const float h =
          plane.head<3>().dot(cloud[static_cast<std::size_t>(i)].getVector3fMap()) + plane[3];
      top[k] = std::max(top[k], h);
    }
    const std::size_t step = std::max<std::size_t>(1, idx.size() / kSamples);
    for (std::size_t j = 0; j < idx.size(); j += step) sample[k].push_back(idx[j]);
  }
  std::vector<std::size_t> root(parts);
  for (std::size_t k = 0; k < parts; ++k) root[k] = k;
  auto find = [&](std::size_t k) {
    while (root[k] != k) k = root[k] = root[root[k]];
    return k;
  };
  for (std::size_t a = 0; a < parts; ++a) {
    for (std::size_t b = a + 1; b < parts; ++b) {
      if (std::abs(top[a] - top[b]) > kSameTop) continue;
      float best = std::numeric_limits<float>::max();
      int pa = -1, pb = -1;
      for (int i : sample[a]) {
        for (int j : sample[b]) {
          const float d = (cloud[static_cast<std::size_t>(i)].getVector3fMap() -
                           cloud[static_cast<std::size_t>(j)].getVector3fMap())
                              .squaredNorm();
          if (d < best) best = d, pa = i, pb = j;
        }
      }
      if (std::sqrt(best) > max_gap) continue;
      const float near = std::min(cloud[static_cast<std::size_t>(pa)].getVector3fMap().norm(),
                                  cloud[static_cast<std::size_t>(pb)].getVector3fMap().norm());
      cv::LineIterator line(cv::Size(width, height), cv::Point(pa % width, pa / width),
                            cv::Point(pb % width, pb / width), 8);
      int between = 0, occluder = 0, shadow = 0;
      for (int n = 0; n < line.count; ++n, ++line) {
        const std::size_t i = static_cast<std::size_t>(line.pos().y) * cloud.width +
                              static_cast<std::size_t>(line.pos().x);
        const int who = owner[i];
        if (who == static_cast<int>(a) || who == static_cast<int>(b)) continue;
        ++between;
        const Eigen::Vector3f p = cloud[i].getVector3fMap();
        if (!p.allFinite()) {
          ++shadow;
        } else if (who >= 0 && p.norm() < near - kNearer) {
          ++occluder;
        } else if (who < 0 && plane.head<3>().dot(p) + plane[3] >= kFloor) {
          ++occluder;  // a hollow object's floor (a bowl's): above the table, below min_height
        }
      }
      // Without depth all the way: the shadow a rim casts across a hollow object's inside, when
      // the parts are that close.
      const bool in_shadow = std::sqrt(best) <= kShadowGap;
      if (between >= 2 && (2 * occluder >= between || in_shadow) &&
          10 * (occluder + shadow) >= 9 * between) {
        root[find(b)] = find(a);
      }
    }
  }
  std::vector<pcl::PointIndices> merged;
  std::vector<int> slot(parts, -1);
  for (std::size_t k = 0; k < clusters.size(); ++k) {
    if (k >= parts) {
      merged.push_back(std::move(clusters[k]));
      continue;
    }
    const std::size_t r = find(k);
    if (slot[r] < 0) {
      slot[r] = static_cast<int>(merged.size());
      merged.emplace_back();
    }
    pcl::Indices& into = merged[static_cast<std::size_t>(slot[r])].indices;
    into.insert(into.end(), clusters[k].indices.begin(), clusters[k].indices.end());
  }
  clusters = std::move(merged);
}

// A box standing on another is one cluster: their faces touch. The lower box's top shows as a
// level surface inside the cluster's height range: many points at one height, well below the
// cluster's top. The cluster is cut just above it when both pieces are objects' sizes.
void SplitStacked(const Cloud& cloud, const Eigen::Vector4f& plane, std::size_t min_points,
                  std::vector<pcl::PointIndices>& clusters) {
  constexpr float kBin = 0.005f, kBelowTop = 0.03f;
  std::vector<pcl::PointIndices> out;
  for (pcl::PointIndices& c : clusters) {
    if (c.indices.size() < 2 * min_points) {
      out.push_back(std::move(c));
      continue;
    }
    std::vector<float> h(c.indices.size());
    float top = 0;
    for (std::size_t k = 0; k < h.size(); ++k) {
      h[k] = plane.head<3>().dot(cloud[static_cast<std::size_t>(c.indices[k])].getVector3fMap()) +
             plane[3];
      top = std::max(top, h[k]);
    }
    const auto bins = static_cast<std::size_t>(top / kBin) + 1;
    std::vector<std::size_t> count(bins, 0);
    for (float v : h)
      ++count[std::min(bins - 1, static_cast<std::size_t>(std::max(0.f, v) / kBin))];
    std::vector<std::size_t> sorted = count;
    std::sort(sorted.begin(), sorted.end());
    const std::size_t median = sorted[sorted.size() / 2];
    // The highest level surface at least kBelowTop under the top: a peak of the histogram.
    int cut = -1;
    const auto last = static_cast<int>((top - kBelowTop) / kBin);
    for (int b = last; b >= 1; --b) {
      const auto k = static_cast<std::size_t>(b);
      const bool peak = count[k] >= count[k - 1] && (k + 1 >= bins || count[k] >= count[k + 1]);
      if (peak && count[k] >= 8 * std::max<std::size_t>(median, 1) &&
          10 * count[k] >= c.indices.size()) {
        cut = b;
        break;
      }
    }
    if (cut < 0) {
      out.push_back(std::move(c));
      continue;
    }
    const float at = (static_cast<float>(cut) + 1.5f) * kBin;
    pcl::PointIndices upper, lower;
    for (std::size_t k = 0; k < h.size(); ++k) {
      (h[k] > at ? upper : lower).indices.push_back(c.indices[k]);
    }
    if (upper.indices.size() >= min_points && lower.indices.size() >= min_points) {
      out.push_back(std::move(upper));
      out.push_back(std::move(lower));
    } else {
      out.push_back(std::move(c));
    }
  }
  clusters = std::move(out);
}

// An unorganized frame: Euclidean clusters (pcl::EuclideanClusterExtraction) of a voxel grid of the
// points above the table, a third of the tolerance wide; each point then joins its nearest grid
// point's cluster. Clustering every point of a 640 x 480 frame took 250 ms
// (docs/results/scenes.md).
std::vector<pcl::PointIndices> EuclideanClusters(const Cloud::Ptr& cloud, const pcl::Indices& above,
                                                 float tolerance) {
  const float leaf = tolerance / 2;
  auto grid = std::make_shared<Cloud>();
  pcl::VoxelGrid<pcl::PointXYZ> voxels;
  voxels.setInputCloud(cloud);
  voxels.setIndices(std::make_shared<pcl::Indices>(above));
  voxels.setLeafSize(leaf, leaf, leaf);
  voxels.filter(*grid);
  if (grid->empty()) return {};
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  tree->setInputCloud(grid);
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
  ec.setClusterTolerance(tolerance);
  ec.setMinClusterSize(1);
  ec.setMaxClusterSize(std::numeric_limits<int>::max());
  ec.setSearchMethod(tree);
  ec.setInputCloud(grid);
  std::vector<pcl::PointIndices> on_grid;
  ec.extract(on_grid);
  std::vector<int> cluster_of(grid->size(), -1);
  for (std::size_t k = 0; k < on_grid.size(); ++k) {
    for (int i : on_grid[k].indices) cluster_of[static_cast<std::size_t>(i)] = static_cast<int>(k);
  }
  std::vector<pcl::PointIndices> clusters(on_grid.size());
  pcl::Indices nearest(1);
  std::vector<float> distance(1);
  for (int i : above) {
    if (tree->nearestKSearch((*cloud)[static_cast<std::size_t>(i)], 1, nearest, distance) == 1) {
      const int k = cluster_of[static_cast<std::size_t>(nearest[0])];
      if (k >= 0) clusters[static_cast<std::size_t>(k)].indices.push_back(i);
    }
  }
  return clusters;
}

SceneObject MakeObject(const PointCloud& scene, pcl::Indices indices) {
  std::sort(indices.begin(), indices.end());
  SceneObject object;
  object.cloud.frame_id = scene.frame_id;
  object.indices.reserve(indices.size());
  object.cloud.points.reserve(indices.size());
  const bool colour = scene.rgb.size() == scene.size();
  for (int i : indices) {
    const auto k = static_cast<std::size_t>(i);
    object.indices.push_back(static_cast<std::uint32_t>(i));
    object.cloud.points.push_back(scene.points[k]);
    if (colour) object.cloud.rgb.push_back(scene.rgb[k]);
  }
  return object;
}

float BoxDiagonal(const Cloud& cloud, const pcl::Indices& indices) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (int i : indices) {
    const Eigen::Vector3f p = cloud[static_cast<std::size_t>(i)].getVector3fMap();
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return (hi - lo).norm();
}

}  // namespace

CleanupOptions SceneObjectCleanup(CleanupOptions cleanup) {
  cleanup.cluster_tolerance = 0;
  return cleanup;
}

Status SceneOptions::Validate() const {
  const SceneOptions& o = *this;
  auto positive = [](float v) { return std::isfinite(v) && v > 0; };
  if (!positive(o.plane_voxel)) return InvalidArgument("scene_plane_voxel must be above 0");
  if (!positive(o.plane_distance)) return InvalidArgument("scene_plane_distance must be above 0");
  if (o.plane_iterations < 1 || o.plane_iterations > 1000000)
    return InvalidArgument("scene_plane_iterations must be 1 to 1000000");
  if (!positive(o.cluster_tolerance)) {
    return InvalidArgument("scene_cluster_tolerance must be above 0");
  }
  if (!(std::isfinite(o.min_height) && o.min_height >= 0 && std::isfinite(o.max_height) &&
        o.max_height > o.min_height)) {
    return InvalidArgument("scene heights need 0 <= scene_min_height < scene_max_height (got " +
                           Str(o.min_height) + ", " + Str(o.max_height) + ")");
  }
  if (o.min_object_points > o.max_object_points) {
    return InvalidArgument("scene_min_object_points is above scene_max_object_points");
  }
  if (!(std::isfinite(o.min_object_size) && std::isfinite(o.max_object_size) &&
        o.min_object_size >= 0 && o.max_object_size > o.min_object_size)) {
    return InvalidArgument(
        "scene object sizes need 0 <= scene_min_object_size < scene_max_object_size");
  }
  if (o.max_objects == 0) return InvalidArgument("scene_max_objects must be at least 1");
  if (o.roi_min && o.roi_max && !(o.roi_min->array() <= o.roi_max->array()).all()) {
    return InvalidArgument("scene region of interest is empty: roi_min is above roi_max");
  }
  if (o.plane && !(o.plane->allFinite() && o.plane->head<3>().norm() > 0)) {
    return InvalidArgument("scene plane needs a finite, non-zero normal (a, b, c)");
  }
  return Status::Ok();
}

StatusOr<SceneSegmentation> SegmentScene(const PointCloud& scene, const SceneOptions& o) {
  if (Status s = o.Validate(); !s.ok()) return s;
  if (scene.size() > o.max_points) {
    return InvalidArgument("scene has " + std::to_string(scene.size()) + " points; at most " +
                           std::to_string(o.max_points) +
                           " (scene_max_points): downsample it or send a region of interest");
  }
  if (!scene.rgb.empty() && scene.rgb.size() != scene.size()) {
    return InvalidArgument("scene has " + std::to_string(scene.rgb.size()) + " colours for " +
                           std::to_string(scene.size()) + " points");
  }
  SceneSegmentation out;
  out.organized = scene.organized();
  auto t0 = Clock::now();
  pcl::Indices finite;
  const Cloud::Ptr cloud = ToPcl(scene, o, finite);
  out.finite_points = finite.size();
  out.timings.filter_ms = MsSince(t0);
  if (finite.size() < 3) {
    return InvalidArgument(
        "scene has " + std::to_string(finite.size()) + " finite points" +
        (o.roi_min || o.roi_max ? " in its region of interest" : "") +
        " (NaN points are skipped); send a frame where the camera sees the table");
  }

  t0 = Clock::now();
  const Fitted fitted = FitPlane(cloud, finite, o);
  out.plane.given = o.plane.has_value();
  out.plane.inliers = o.plane ? 0 : fitted.inliers.size();
  out.plane.coefficients = fitted.plane;
  out.timings.plane_ms = MsSince(t0);
  if (fitted.inliers.size() < std::max<std::size_t>(o.min_plane_points, 3)) {
    return FailedPrecondition(
        std::string(o.plane ? "the given plane has "
                            : "no support plane found: the best plane has ") +
        std::to_string(fitted.inliers.size()) + " of " + std::to_string(fitted.grid->size()) +
        " grid points within " + Str(o.plane_distance) + " of it, fewer than " +
        std::to_string(o.min_plane_points) +
        " (scene_min_plane_points); point the camera at the table, give the plane, or check "
        "that the cloud is in metres");
  }

  t0 = Clock::now();
  const Cloud::Ptr hull = TableHull(fitted.grid, fitted.inliers, fitted.plane);
  pcl::Indices above;
  if (hull->size() >= 3) above = AbovePlane(cloud, finite, hull, fitted.plane, o);
  out.above_points = above.size();
  out.timings.above_ms = MsSince(t0);

  t0 = Clock::now();
  std::vector<pcl::PointIndices> clusters;
  if (!above.empty()) {
    clusters = out.organized ? OrganizedClusters(*cloud, above, o.cluster_tolerance)
                             : EuclideanClusters(cloud, above, o.cluster_tolerance);
    if (out.organized && o.merge_occluded > 0) {
      MergeOccludedParts(*cloud, fitted.plane, o.merge_occluded, o.min_height, clusters);
    }
    if (o.split_stacked) SplitStacked(*cloud, fitted.plane, o.min_object_points, clusters);
  }
  std::sort(clusters.begin(), clusters.end(),
            [](const auto& a, const auto& b) { return a.indices.size() > b.indices.size(); });
  for (pcl::PointIndices& c : clusters) {
    const std::size_t n = c.indices.size();
    const float size = BoxDiagonal(*cloud, c.indices);
    if (n < o.min_object_points || size < o.min_object_size) {
      ++out.too_small;
    } else if (n > o.max_object_points || size > o.max_object_size) {
      ++out.too_large;
    } else if (out.objects.size() >= o.max_objects) {
      ++out.beyond_max;
    } else {
      out.objects.push_back(MakeObject(scene, std::move(c.indices)));
    }
  }
  out.timings.cluster_ms = MsSince(t0);

  if (out.objects.empty()) {
    if (above.empty()) {
      out.diagnosis = "no point lies between " + Str(o.min_height) + " and " + Str(o.max_height) +
                      " above the support plane inside its outline: the table looks empty";
    } else {
      out.diagnosis = std::to_string(above.size()) + " points lie above the table in " +
                      std::to_string(clusters.size()) + " clusters, " +
                      std::to_string(out.too_small) + " too small (scene_min_object_points " +
                      std::to_string(o.min_object_points) + ", scene_min_object_size " +
                      Str(o.min_object_size) + ") and " + std::to_string(out.too_large) +
                      " too large (scene_max_object_points, scene_max_object_size)";
    }
  }
  return out;
}

}  // namespace orthonet
