#include "orthonet/core/scenes/scene_keys.h"

namespace orthonet {

const std::vector<SceneKey>& SceneKeys() {
  using S = settings::KeysOf<SceneOptions>;
  static const std::vector<SceneKey> keys = {
      S::Number<std::size_t>(
          "scene_max_points",
          "RecognizeScene refuses larger scenes (points, NaNs of an organized cloud included)",
          [](SceneOptions& p) -> std::size_t& { return p.max_points; }, std::size_t{1}),
      S::Number<float>(
          "scene_plane_voxel",
          "leaf of the voxel grid (pcl::VoxelGrid) the support plane is fitted on, cloud units",
          [](SceneOptions& p) -> float& { return p.plane_voxel; }, 1e-6f, 1e6f),
      S::Number<float>(
          "scene_plane_distance",
          "RANSAC (pcl::SACSegmentation): a point this close to a plane is one of its inliers",
          [](SceneOptions& p) -> float& { return p.plane_distance; }, 1e-6f, 1e6f),
      S::Number<std::uint32_t>(
          "scene_plane_iterations", "RANSAC tries for the support plane",
          [](SceneOptions& p) -> std::uint32_t& { return p.plane_iterations; }, 1u, 1'000'000u),
      S::Number<std::size_t>(
          "scene_min_plane_points",
          "a support plane has at least this many voxel-grid inliers; else the scene is refused "
          "(FAILED_PRECONDITION)",
          [](SceneOptions& p) -> std::size_t& { return p.min_plane_points; }, std::size_t{3}),
      S::Number<float>(
          "scene_min_height",
          "object points lie at least this high above the support plane (below: the table and "
          "its noise)",
          [](SceneOptions& p) -> float& { return p.min_height; }),
      S::Number<float>(
          "scene_max_height", "object points lie at most this high above the support plane",
          [](SceneOptions& p) -> float& { return p.max_height; }, 0.0f, kMaxSceneHeight),
      S::Number<float>(
          "scene_cluster_tolerance",
          "points of one object are at most this far from a neighbour (organized clouds: "
          "adjacent "
          "pixels, scaled by depth^2 beyond 1 unit, as depth noise grows)",
          [](SceneOptions& p) -> float& { return p.cluster_tolerance; }, 1e-6f, 1e6f),
      S::Number<float>(
          "scene_merge_occluded",
          "organized scenes: the parts of an object seen on both sides of a nearer one (or a "
          "bowl's walls) are merged when at most this far apart, their tops level; 0 = off",
          [](SceneOptions& p) -> float& { return p.merge_occluded; }, 0.0f, 10.0f),
      S::Bool("scene_split_stacked",
              "a cluster with a level surface well below its top (a box standing on a box) is cut "
              "above that surface",
              [](SceneOptions& p) -> bool& { return p.split_stacked; }),
      S::Number<std::size_t>("scene_min_object_points",
                             "a scene object has at least this many points",
                             [](SceneOptions& p) -> std::size_t& { return p.min_object_points; }),
      S::Number<std::size_t>("scene_max_object_points",
                             "a scene object has at most this many points",
                             [](SceneOptions& p) -> std::size_t& { return p.max_object_points; }),
      S::Number<float>("scene_min_object_size",
                       "a scene object's bounding box diagonal is at least this, cloud units",
                       [](SceneOptions& p) -> float& { return p.min_object_size; }),
      S::Number<float>("scene_max_object_size",
                       "a scene object's bounding box diagonal is at most this, cloud units",
                       [](SceneOptions& p) -> float& { return p.max_object_size; }),
      S::Number<std::size_t>(
          "scene_max_objects",
          "RecognizeScene recognizes at most this many objects per scene, the largest first",
          [](SceneOptions& p) -> std::size_t& { return p.max_objects; }, std::size_t{1},
          std::size_t{256})};
  return keys;
}

}  // namespace orthonet
