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

#include "scenes/cluster_repair.h"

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
  // The prism projects every point it is given onto its plane before it looks at heights; most
  // of a frame (the table, the floor, the walls) is not at an object's height, so only points
  // near those heights go in. The hull lies on `plane` (TableHull projected it there), so the
  // prism's own plane, fitted to the hull, is `plane` to float rounding; the margin keeps every
  // point the prism would keep (docs/results/speed.md).
  const float margin = 1e-3f * (o.max_height - o.min_height);
  auto candidates = std::make_shared<pcl::Indices>();
  for (int i : finite) {
    const float h =
        plane.head<3>().dot((*cloud)[static_cast<std::size_t>(i)].getVector3fMap()) + plane[3];
    if (h >= o.min_height - margin && h <= o.max_height + margin) candidates->push_back(i);
  }
  if (candidates->empty()) return {};
  pcl::ExtractPolygonalPrismData<pcl::PointXYZ> prism;
  prism.setInputCloud(cloud);
  prism.setIndices(candidates);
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
        o.max_height > o.min_height && o.max_height <= kMaxSceneHeight)) {
    return InvalidArgument(
        "scene heights need 0 <= scene_min_height < scene_max_height <= " + Str(kMaxSceneHeight) +
        " (got " + Str(o.min_height) + ", " + Str(o.max_height) + ")");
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
