#include "orthonet/core/geometry/object_cleanup.h"

#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/surface/mls.h>

#include <boost/pending/disjoint_sets.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace orthonet {
namespace {

pcl::PointCloud<pcl::PointXYZ>::Ptr ToPcl(const PointCloud& cloud) {
  auto out = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  out->reserve(cloud.size());
  for (const auto& p : cloud.points) out->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  return out;
}

// The points (and colours) at `keep`, in that order.
PointCloud Subset(const PointCloud& cloud, const pcl::Indices& keep) {
  PointCloud out;
  out.frame_id = cloud.frame_id;
  out.points.reserve(keep.size());
  for (int i : keep) out.points.push_back(cloud.points[static_cast<std::size_t>(i)]);
  if (!cloud.rgb.empty()) {
    out.rgb.reserve(keep.size());
    for (int i : keep) out.rgb.push_back(cloud.rgb[static_cast<std::size_t>(i)]);
  }
  return out;
}

PointCloud VoxelDownsample(const PointCloud& cloud, float leaf) {
  PointCloud out;
  out.frame_id = cloud.frame_id;
  if (cloud.rgb.empty()) {
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    grid.setInputCloud(ToPcl(cloud));
    grid.setLeafSize(leaf, leaf, leaf);
    pcl::PointCloud<pcl::PointXYZ> filtered;
    grid.filter(filtered);
    for (const auto& p : filtered) out.points.emplace_back(p.x, p.y, p.z);
    return out;
  }
  auto in = std::make_shared<pcl::PointCloud<pcl::PointXYZRGB>>();
  in->reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.points[i];
    const auto& c = cloud.rgb[i];
    in->push_back(pcl::PointXYZRGB(p.x(), p.y(), p.z(), c[0], c[1], c[2]));
  }
  pcl::VoxelGrid<pcl::PointXYZRGB> grid;
  grid.setInputCloud(in);
  grid.setLeafSize(leaf, leaf, leaf);
  pcl::PointCloud<pcl::PointXYZRGB> filtered;
  grid.filter(filtered);
  for (const auto& p : filtered) {
    out.points.emplace_back(p.x, p.y, p.z);
    out.rgb.push_back({p.r, p.g, p.b});
  }
  return out;
}

// About `target` points: a surface sampled on a grid of leaf l has ~ area / l^2 points, so each
// try scales the leaf by sqrt(points / target). The first guess takes the box's surface as the
// area; outliers inflate it, and the tries correct for that.
PointCloud DownsampleTo(const PointCloud& cloud, std::size_t target) {
  Eigen::Vector3f lo = cloud.points.front(), hi = lo;
  for (const auto& p : cloud.points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3f e = hi - lo;
  const double area = 2.0 * (e.x() * e.y() + e.y() * e.z() + e.z() * e.x());
  double leaf = std::sqrt(std::max(area, 1e-30) / static_cast<double>(target));
  PointCloud best;
  for (int attempt = 0; attempt < 6; ++attempt) {
    PointCloud down = VoxelDownsample(cloud, static_cast<float>(leaf));
    const double ratio = static_cast<double>(down.size()) / static_cast<double>(target);
    // Keep the largest result within the target (or the smallest, while every try is above it).
    if (best.empty() ||
        (down.size() <= target && (best.size() > target || down.size() > best.size())) ||
        (best.size() > target && down.size() < best.size())) {
      best = std::move(down);
    }
    if (ratio > 0.9 && ratio <= 1.0) break;
    leaf *= std::sqrt(std::max(ratio, 1e-3)) * (ratio > 1.0 ? 1.02 : 0.98);
  }
  return best;
}

// The cloud's spacing: the median over its points of the distance to their k-th nearest
// neighbour. Not the nearest one: randomly sampled surfaces (CAD clouds, sensor pixels after a
// voxel grid) have close pairs with wide gaps between, and clusters joined at the nearest
// neighbour's distance fall apart into hundreds of pieces.
constexpr int kSpacingNeighbours = 8;
constexpr int kSearched = kSpacingNeighbours + 1;  // a point is its own nearest

// Every point's kSearched nearest points (fewer in a smaller cloud), squared distances ascending.
struct NearestPoints {
  std::vector<int> indices;  // kSearched per point
  std::vector<float> squared;
  std::vector<int> found;  // per point
};

NearestPoints FindNearest(const pcl::PointCloud<pcl::PointXYZ>& cloud,
                          const pcl::search::KdTree<pcl::PointXYZ>& tree) {
  NearestPoints out;
  out.indices.resize(cloud.size() * kSearched);
  out.squared.resize(cloud.size() * kSearched);
  out.found.resize(cloud.size());
  pcl::Indices idx(kSearched);
  std::vector<float> sq(kSearched);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const int n = tree.nearestKSearch(cloud[i], kSearched, idx, sq);
    std::copy_n(idx.begin(), n, out.indices.begin() + static_cast<std::ptrdiff_t>(i * kSearched));
    std::copy_n(sq.begin(), n, out.squared.begin() + static_cast<std::ptrdiff_t>(i * kSearched));
    out.found[i] = n;
  }
  return out;
}

double MedianSpacing(const NearestPoints& nearest) {
  std::vector<float> kth;
  kth.reserve(nearest.found.size());
  for (std::size_t i = 0; i < nearest.found.size(); ++i) {
    if (nearest.found[i] == kSearched) {
      kth.push_back(std::sqrt(nearest.squared[i * kSearched + kSpacingNeighbours]));
    }
  }
  if (kth.empty()) return 0;
  auto mid = kth.begin() + static_cast<std::ptrdiff_t>(kth.size() / 2);
  std::nth_element(kth.begin(), mid, kth.end());
  return *mid;
}

// The largest Euclidean cluster (points joined by steps shorter than the tolerance) and every
// cluster of at least keep_fraction of its size, in the cloud's point order: the clusters of
// pcl::EuclideanClusterExtraction, without a radius search from every point. The neighbours that
// the spacing needed already join most points; a step that they miss and that joins two of their
// groups starts (or ends) at a point outside the largest one, so only those points search their
// radius. A clean object then needs no radius search at all (measured: docs/results/speed.md).
pcl::Indices MainClusters(const PointCloud& cloud, double tolerance_spacings,
                          double keep_fraction) {
  const auto pc = ToPcl(cloud);
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  tree->setInputCloud(pc);
  const NearestPoints nearest = FindNearest(*pc, *tree);
  const double spacing = MedianSpacing(nearest);
  const int n = static_cast<int>(cloud.size());
  pcl::Indices all(cloud.size());
  std::iota(all.begin(), all.end(), 0);
  if (!(spacing > 0)) return all;  // duplicated points: nothing to measure distances by
  // As pcl::EuclideanClusterExtraction rounds it, and what pcl::KdTreeFLANN's radius search then
  // keeps: squared distances below the float of its square.
  const auto tolerance = static_cast<float>(tolerance_spacings * spacing);
  const auto within = static_cast<float>(static_cast<double>(tolerance) * tolerance);
  std::vector<int> rank(cloud.size()), parent(cloud.size());
  boost::disjoint_sets<int*, int*> clusters(rank.data(), parent.data());
  for (int i = 0; i < n; ++i) clusters.make_set(i);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < nearest.found[static_cast<std::size_t>(i)]; ++j) {
      const std::size_t at = static_cast<std::size_t>(i) * kSearched + static_cast<std::size_t>(j);
      if (nearest.squared[at] < within) clusters.union_set(i, nearest.indices[at]);
    }
  }
  auto sizes = [&] {
    std::vector<int> size(cloud.size(), 0);
    for (int i = 0; i < n; ++i) ++size[static_cast<std::size_t>(clusters.find_set(i))];
    return size;
  };
  std::vector<int> size = sizes();
  const int largest = static_cast<int>(std::max_element(size.begin(), size.end()) - size.begin());
  if (size[static_cast<std::size_t>(largest)] < n) {
    // The clusters are the same whatever order a radius search gives its neighbours in.
    tree->setSortedResults(false);
    pcl::Indices found;
    std::vector<float> sq;
    for (int i = 0; i < n; ++i) {
      if (clusters.find_set(i) == clusters.find_set(largest)) continue;
      tree->radiusSearch((*pc)[static_cast<std::size_t>(i)], tolerance, found, sq);
      for (int j : found) clusters.union_set(i, j);
    }
    size = sizes();
  }
  const int most = *std::max_element(size.begin(), size.end());
  if (most == n) return all;
  pcl::Indices keep;
  for (int i = 0; i < n; ++i) {
    if (static_cast<double>(size[static_cast<std::size_t>(clusters.find_set(i))]) >=
        keep_fraction * most) {
      keep.push_back(i);
    }
  }
  return keep;
}

pcl::Indices StatisticalInliers(const PointCloud& cloud, std::size_t neighbours, double stddev) {
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
  sor.setInputCloud(ToPcl(cloud));
  sor.setMeanK(static_cast<int>(neighbours));
  sor.setStddevMulThresh(stddev);
  pcl::Indices keep;
  sor.filter(keep);
  return keep;
}

// Every point moved onto the MLS surface of its neighbours within radius_spacings spacings. The
// points keep their order and colours; a point whose neighbourhood is too small to fit stays.
bool Smooth(PointCloud& cloud, double radius_spacings) {
  const auto pc = ToPcl(cloud);
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  tree->setInputCloud(pc);
  const double spacing = MedianSpacing(FindNearest(*pc, *tree));
  if (!(spacing > 0)) return false;
  pcl::MovingLeastSquares<pcl::PointXYZ, pcl::PointXYZ> mls;
  mls.setInputCloud(pc);
  mls.setSearchMethod(tree);
  mls.setSearchRadius(radius_spacings * spacing);
  mls.setPolynomialOrder(2);
  mls.setComputeNormals(false);
  pcl::PointCloud<pcl::PointXYZ> out;
  mls.process(out);
  // Without upsampling, MLS gives one point per input point that had enough neighbours.
  const pcl::PointIndicesPtr source = mls.getCorrespondingIndices();
  if (!source || source->indices.size() != out.size()) return false;
  bool moved = false;
  for (std::size_t j = 0; j < out.size(); ++j) {
    const auto i = static_cast<std::size_t>(source->indices[j]);
    if (i < cloud.size() && std::isfinite(out[j].x) && std::isfinite(out[j].y) &&
        std::isfinite(out[j].z)) {
      cloud.points[i] = Eigen::Vector3f(out[j].x, out[j].y, out[j].z);
      moved = true;
    }
  }
  return moved;
}

}  // namespace

CleanupOptions SensorCleanupDefaults() {
  CleanupOptions o;
  o.max_points = 4096;
  o.outlier_neighbours = 0;
  o.cluster_tolerance = 2.0;
  o.cluster_keep_fraction = 0.01;
  return o;
}

CleanupOptions CutViewCleanup(CleanupOptions cleanup) {
  cleanup.smoothing_radius = 0;
  return cleanup;
}

PointCloud CleanObjectCloud(PointCloud cloud, const CleanupOptions& options, std::size_t min_points,
                            CleanupReport* report) {
  CleanupReport r;
  r.received = cloud.size();
  const std::size_t floor = std::max<std::size_t>(min_points, 3);
  // Too few points to clean, or colours that validation will refuse anyway: as received.
  const bool cleanable =
      cloud.size() > floor && (cloud.rgb.empty() || cloud.rgb.size() == cloud.size());
  if (cleanable && options.max_points > 0 && cloud.size() > options.max_points &&
      options.max_points >= floor) {
    PointCloud down = DownsampleTo(cloud, options.max_points);
    if (down.size() >= floor) cloud = std::move(down);
  }
  r.downsampled = cloud.size();
  if (cleanable && options.outlier_neighbours > 0 && cloud.size() > options.outlier_neighbours) {
    const pcl::Indices keep =
        StatisticalInliers(cloud, options.outlier_neighbours, options.outlier_stddev);
    if (keep.size() >= floor && keep.size() < cloud.size()) cloud = Subset(cloud, keep);
  }
  r.after_outliers = cloud.size();
  if (cleanable && options.cluster_tolerance > 0) {
    const pcl::Indices keep =
        MainClusters(cloud, options.cluster_tolerance, options.cluster_keep_fraction);
    if (keep.size() >= floor && keep.size() < cloud.size()) cloud = Subset(cloud, keep);
  }
  r.after_clusters = cloud.size();
  if (cleanable && options.smoothing_radius > 0)
    r.smoothed = Smooth(cloud, options.smoothing_radius);
  if (report) *report = r;
  return cloud;
}

Status CleanupOptions::Validate() const {
  auto at_least = [](double v, double min) { return std::isfinite(v) && v >= min; };
  if (!(std::isfinite(outlier_stddev) && outlier_stddev > 0)) {
    return InvalidArgument("cleanup_outlier_stddev must be a number above 0");
  }
  if (!at_least(cluster_tolerance, 0)) {
    return InvalidArgument("cleanup_cluster_tolerance must be a number >= 0 (0 = off)");
  }
  if (!(at_least(cluster_keep_fraction, 0) && cluster_keep_fraction <= 1)) {
    return InvalidArgument("cleanup_cluster_keep_fraction must be between 0 and 1");
  }
  if (!at_least(smoothing_radius, 0)) {
    return InvalidArgument("cleanup_smoothing_radius must be a number >= 0 (0 = off)");
  }
  return Status::Ok();
}

}  // namespace orthonet
