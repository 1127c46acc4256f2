// Scene segmentation: the objects standing on a table, cut out of a whole depth frame. The steps
// are PCL's tabletop pipeline: the support plane by RANSAC (pcl::SACSegmentation) on a voxel
// grid, the points above it inside its convex hull (pcl::ExtractPolygonalPrismData), then
// clusters: connected components of the pixel grid for an organized cloud (a depth frame;
// pcl::OrganizedConnectedComponentSegmentation), Euclidean clusters otherwise
// (pcl::EuclideanClusterExtraction), kept when their size is an object's. Distances are in the
// cloud's units (metres for a sensor). Defaults were measured (docs/results/scenes.md).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "orthonet/core/geometry/cloud.h"
#include "orthonet/core/geometry/object_cleanup.h"
#include "orthonet/core/status.h"

namespace orthonet {

// The highest scene_max_height, in the cloud's units: above any table's objects even in
// millimetres, and it bounds the height histogram that splits stacked objects (5 mm bins).
constexpr float kMaxSceneHeight = 1000.0f;

struct SceneOptions {
  // Scenes with more points (NaNs included) are refused: a 1280 x 960 frame has 1.2 million.
  std::size_t max_points = 2'500'000;
  // Region of interest in the cloud's frame: points outside [roi_min, roi_max] are ignored.
  std::optional<Eigen::Vector3f> roi_min, roi_max;
  // The support plane a x + b y + c z + d = 0 when the caller knows it (a fixed camera); else
  // RANSAC finds the dominant plane on a voxel grid of `plane_voxel`, its inliers within
  // `plane_distance`, in `plane_iterations` tries. A plane of fewer than `min_plane_points` grid
  // points (or none) is no table: the scene is refused.
  std::optional<Eigen::Vector4f> plane;
  float plane_voxel = 0.01f;
  float plane_distance = 0.01f;
  std::uint32_t plane_iterations = 200;
  std::size_t min_plane_points = 200;
  // An object point lies between these heights above the plane (on the side of the cloud's origin,
  // where the camera is, unless the plane is given: then on the side its normal points to).
  float min_height = 0.01f;
  float max_height = 0.5f;
  // Neighbouring points closer than this join one object (organized clouds: adjacent pixels, the
  // tolerance growing with the square of the depth beyond 1 m, as a depth camera's noise does).
  float cluster_tolerance = 0.01f;
  // Organized clouds: the parts of an object seen left and right of a nearer one are merged when
  // at most this far apart (their tops level, the pixels between them the occluder's). 0 = off.
  float merge_occluded = 0.15f;
  // A cluster with a level surface well below its top (a box on a box) is cut above it.
  bool split_stacked = true;
  // An object has at least / at most this many points and a box diagonal within these sizes.
  std::size_t min_object_points = 200;
  std::size_t max_object_points = 500'000;
  float min_object_size = 0.03f;
  float max_object_size = 1.0f;
  // The largest objects first, at most this many.
  std::size_t max_objects = 20;

  // OK when every field is in its range; else INVALID_ARGUMENT naming the setting (as orthonetd
  // calls it) and what it accepts.
  Status Validate() const;
};

// The support plane: unit normal (a, b, c) pointing to the objects' side, and d.
struct ScenePlane {
  Eigen::Vector4f coefficients = Eigen::Vector4f::Zero();
  std::size_t inliers = 0;  // grid points within plane_distance (0 when the plane was given)
  bool given = false;
};

struct SceneObject {
  std::vector<std::uint32_t> indices;  // into the scene's points (pixels when organized), ascending
  PointCloud cloud;                    // those points, with their colours
};

// Milliseconds per stage.
struct SceneTimings {
  double filter_ms = 0;  // finite points, region of interest
  double plane_ms = 0;   // voxel grid and RANSAC
  double above_ms = 0;   // convex hull and prism
  double cluster_ms = 0;
  double total_ms() const { return filter_ms + plane_ms + above_ms + cluster_ms; }
};

struct SceneSegmentation {
  ScenePlane plane;
  std::vector<SceneObject> objects;  // largest first
  std::size_t finite_points = 0;     // inside the region of interest
  std::size_t above_points = 0;      // above the plane, inside its hull
  // Clusters left out: too few points or too small, too many points or too large, beyond
  // max_objects.
  std::size_t too_small = 0, too_large = 0, beyond_max = 0;
  bool organized = false;
  SceneTimings timings;
  // Why no object was found, in words a person can act on; empty when objects were found.
  std::string diagnosis;
};

// Segments `scene`. Its NaN points are skipped; an organized cloud (width x height points) keeps
// them in place so that indices are pixels. INVALID_ARGUMENT for a scene with too many points,
// no finite point, or options that contradict each other; FAILED_PRECONDITION when no support
// plane is found. A table with nothing on it is OK with no objects and a diagnosis.
StatusOr<SceneSegmentation> SegmentScene(const PointCloud& scene, const SceneOptions& options);

// How a scene's objects are cleaned: as `cleanup` says, less its clustering (an object of a scene
// is one cluster already; clustering it again costs ~10 ms per object for nothing).
CleanupOptions SceneObjectCleanup(CleanupOptions cleanup);

}  // namespace orthonet
