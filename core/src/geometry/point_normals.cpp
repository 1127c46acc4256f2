#include "geometry/point_normals.h"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <Eigen/Eigenvalues>
#include <algorithm>

namespace orthonet {

std::vector<Eigen::Vector3f> EstimateNormals(const std::vector<Eigen::Vector3f>& points,
                                             int neighbours) {
  std::vector<Eigen::Vector3f> normals(points.size(), Eigen::Vector3f::Zero());
  const int k = std::min<int>(std::max(neighbours, 3), static_cast<int>(points.size()));
  if (k < 3) return normals;
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->reserve(points.size());
  for (const auto& p : points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  pcl::search::KdTree<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  std::vector<int> index;
  std::vector<float> sq_dist;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (tree.nearestKSearch(static_cast<int>(i), k, index, sq_dist) < 3) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int j : index) mean += points[static_cast<std::size_t>(j)].cast<double>();
    mean /= static_cast<double>(index.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (int j : index) {
      const Eigen::Vector3d d = points[static_cast<std::size_t>(j)].cast<double>() - mean;
      cov += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    const Eigen::Vector3d values = eig.eigenvalues();  // ascending
    // A neighbourhood on a line (second value ~0) has no plane and so no normal.
    if (!(values(2) > 0) || !(values(1) > 1e-9 * values(2))) continue;
    normals[i] = eig.eigenvectors().col(0).cast<float>().normalized();
  }
  return normals;
}

}  // namespace orthonet
