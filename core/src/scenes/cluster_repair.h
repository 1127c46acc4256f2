// The clusters of a tabletop frame put right before they become objects: the parts of one object
// seen on both sides of a nearer one merged, and a box standing on a box cut above the lower
// one's top. core's own (SegmentScene's steps), on PCL's types.
#pragma once

#include <pcl/PointIndices.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace orthonet {

// An object behind another one is seen as two or more parts, left and right of the one in front;
// a bowl, as its front and back walls once its floor (lower than min_height) is cut with the
// table. Parts are merged when they are one object's: their tops at the same height above the
// table, at most max_gap apart, and the pixels on the image line between their nearest points
// mostly those of something nearer the camera (the occluder), without depth (its shadow) or
// above the table yet below min_height (a floor). `cloud` is organized.
void MergeOccludedParts(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Eigen::Vector4f& plane,
                        float max_gap, float min_height, std::vector<pcl::PointIndices>& clusters);

// A box standing on another is one cluster: their faces touch. The lower box's top shows as a
// level surface inside the cluster's height range: many points at one height, well below the
// cluster's top. The cluster is cut just above it when both pieces are objects' sizes.
void SplitStacked(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Eigen::Vector4f& plane,
                  std::size_t min_points, std::vector<pcl::PointIndices>& clusters);

}  // namespace orthonet
