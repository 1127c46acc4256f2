// Object cleanup: what a cloud cut out of a depth frame needs before its reference frame. A
// segmentation mask leaks background and flying pixels, and the projection planes are sized by the
// bounding box, so a few stray points shrink the object to a dot; a dense crop (a RealSense frame
// has 300,000+ points) costs time and says no more than a few thousand. Every step is a PCL filter;
// distances are multiples of the cloud's own point spacing, so one setting serves clouds in metres
// and CAD clouds of any scale. Defaults were measured (docs/results/sensor_views.md).
#pragma once

#include <cstddef>

#include "orthonet/core/geometry/cloud.h"
#include "orthonet/core/status.h"

namespace orthonet {

struct CleanupOptions {
  // A cloud with more points is voxel-downsampled (pcl::VoxelGrid) to about this many, the leaf
  // chosen from the cloud; colours are averaged per voxel. 0 = never.
  std::size_t max_points = 0;
  // Statistical outlier removal (pcl::StatisticalOutlierRemoval): a point whose mean distance to
  // its `outlier_neighbours` nearest points is more than `outlier_stddev` standard deviations
  // above the cloud's mean is dropped. 0 neighbours = off.
  std::size_t outlier_neighbours = 0;
  double outlier_stddev = 2.0;
  // Euclidean clusters (those of pcl::EuclideanClusterExtraction) with this tolerance, in multiples
  // of the cloud's spacing (the median distance of a point to its 8th nearest neighbour, a radius
  // that holds 8 points on the surface): the largest cluster is kept, with every other cluster of
  // at least `cluster_keep_fraction` of its points (an object's parts that a sparse sampling leaves
  // apart, a chair's legs). 0 = off.
  double cluster_tolerance = 0;
  double cluster_keep_fraction = 0.1;
  // Moving least squares (pcl::MovingLeastSquares, second-order polynomial): every point moves
  // onto the surface fitted to its neighbours within this many spacings, which takes a depth
  // sensor's noise across the surface off (the projections of a noisy wall are thick). It moves
  // every point of every cloud, so the memory's fingerprint names it (MemoryFingerprint). 0 = off
  // (the daemon's default: see docs/results/sensor_views.md for what it gains and costs).
  double smoothing_radius = 0;

  bool enabled() const {
    return max_points > 0 || outlier_neighbours > 0 || cluster_tolerance > 0 ||
           smoothing_radius > 0;
  }

  // OK when every field is in its range; else INVALID_ARGUMENT naming the setting (as orthonetd
  // calls it) and what it accepts.
  Status Validate() const;
};

// What the daemon cleans with unless told otherwise (measured: docs/results/sensor_views.md).
CleanupOptions SensorCleanupDefaults();

// For a view cut out of an object cleaned already (TeachRequest.camera_views): the same cleanup
// without the smoothing the object had (a second pass would smooth a taught view more than a
// robot's own view of the object is).
CleanupOptions CutViewCleanup(CleanupOptions cleanup);

// How many points each step left, for logs and the evaluation.
struct CleanupReport {
  std::size_t received = 0, downsampled = 0, after_outliers = 0, after_clusters = 0;
  bool smoothed = false;  // the points were moved (smoothing_radius)
};

// The cleaned cloud: points (and colours) that survive, in their original order except after
// downsampling, moved onto their surface when smoothing is on. Non-finite points must already be
// gone (validation refuses them). Never returns fewer than `min_points` points when the cloud had
// that many: a step that would leave fewer is skipped (the cloud is then judged by validation as it
// is).
PointCloud CleanObjectCloud(PointCloud cloud, const CleanupOptions& options, std::size_t min_points,
                            CleanupReport* report = nullptr);

}  // namespace orthonet
