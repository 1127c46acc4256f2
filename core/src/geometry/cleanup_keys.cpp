#include "orthonet/core/geometry/cleanup_keys.h"

namespace orthonet {

const std::vector<CleanupKey>& CleanupKeys() {
  using C = settings::KeysOf<CleanupOptions>;
  static const std::vector<CleanupKey> keys = {
      C::Number<std::size_t>(
          "cleanup_max_points",
          "a view with more points is voxel-downsampled (pcl::VoxelGrid) to about this many "
          "before its frame; 0 = never",
          [](CleanupOptions& p) -> std::size_t& { return p.max_points; }, std::size_t{0},
          std::size_t{10'000'000}),
      C::Number<std::size_t>(
          "cleanup_outlier_neighbours",
          "statistical outlier removal (pcl::StatisticalOutlierRemoval): neighbours a point's "
          "mean distance is taken over; 0 = off",
          [](CleanupOptions& p) -> std::size_t& { return p.outlier_neighbours; }, std::size_t{0},
          std::size_t{256}),
      C::Number<double>(
          "cleanup_outlier_stddev",
          "statistical outlier removal drops a point whose mean neighbour distance exceeds the "
          "cloud's mean by this many standard deviations",
          [](CleanupOptions& p) -> double& { return p.outlier_stddev; }, 0.1, 100.0),
      C::Number<double>(
          "cleanup_cluster_tolerance",
          "Euclidean clusters (pcl::EuclideanClusterExtraction) this many median point spacings "
          "apart are separate; the largest is kept with every cluster of at least "
          "cleanup_cluster_keep_fraction of its size (stray background points of a segmentation "
          "mask go); 0 = off",
          [](CleanupOptions& p) -> double& { return p.cluster_tolerance; }, 0.0, 1000.0),
      C::Number<double>(
          "cleanup_cluster_keep_fraction",
          "a cluster this large relative to the largest is part of the object",
          [](CleanupOptions& p) -> double& { return p.cluster_keep_fraction; }, 0.0, 1.0),
      C::Number<double>(
          "cleanup_smoothing_radius",
          "moving least squares (pcl::MovingLeastSquares): every point moves onto the surface "
          "fitted to its neighbours within this many median point spacings (a depth sensor's "
          "noise); the memory's fingerprint names it, so changing it needs --reencode; 0 = off",
          [](CleanupOptions& p) -> double& { return p.smoothing_radius; }, 0.0, 100.0)};
  return keys;
}

}  // namespace orthonet
