// Includes PCL's feature headers; kept apart from the rest of core for compile time.
#include "orthonet/core/encoders/vfh_encoder.h"

#include <pcl/features/normal_3d.h>
#include <pcl/features/vfh.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <cmath>
#include <sstream>

namespace orthonet {

std::string VfhEncoder::fingerprint() const {
  std::ostringstream os;
  os << "vfh/v1/normal_radius=" << options_.normal_radius
     << "/viewpoint=" << options_.viewpoint_distance << "/size_component/normalized";
  return os.str();
}

StatusOr<Descriptor> VfhEncoder::Encode(const PreparedObject& object) const {
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->reserve(object.cloud.size());
  for (const auto& p : object.cloud.points) cloud->push_back({p.x(), p.y(), p.z()});
  const double diagonal = object.frame.size().norm();
  auto tree = pcl::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  auto normals = pcl::make_shared<pcl::PointCloud<pcl::Normal>>();
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setInputCloud(cloud);
  ne.setSearchMethod(tree);
  ne.setRadiusSearch(options_.normal_radius * diagonal);
  ne.compute(*normals);
  // Points whose neighbourhood was too small get NaN normals; VFH needs finite ones.
  auto kept = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  auto kept_normals = pcl::make_shared<pcl::PointCloud<pcl::Normal>>();
  for (std::size_t i = 0; i < cloud->size(); ++i) {
    const auto& n = (*normals)[i];
    if (std::isfinite(n.normal_x) && std::isfinite(n.normal_y) && std::isfinite(n.normal_z)) {
      kept->push_back((*cloud)[i]);
      kept_normals->push_back(n);
    }
  }
  if (kept->size() < 3) return InvalidArgument("VFH: too few points with a surface normal");
  const Eigen::Vector3d vp =
      object.frame.origin + options_.viewpoint_distance * diagonal * object.frame.axes.col(2);
  pcl::VFHEstimation<pcl::PointXYZ, pcl::Normal, pcl::VFHSignature308> vfh;
  vfh.setInputCloud(kept);
  vfh.setInputNormals(kept_normals);
  vfh.setSearchMethod(pcl::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
  vfh.setViewPoint(static_cast<float>(vp.x()), static_cast<float>(vp.y()),
                   static_cast<float>(vp.z()));
  vfh.setNormalizeBins(true);
  vfh.setNormalizeDistance(true);
  vfh.setFillSizeComponent(true);
  pcl::PointCloud<pcl::VFHSignature308> out;
  vfh.compute(out);
  if (out.size() != 1) return Internal("VFH produced no signature");
  Descriptor d(out[0].histogram, out[0].histogram + 308);
  for (float& v : d) {
    if (!std::isfinite(v)) return Internal("VFH produced a non-finite value");
    v = std::max(0.0f, v);
  }
  return d;
}

Status VfhOptions::Validate() const {
  if (!(std::isfinite(normal_radius) && normal_radius > 0)) {
    return InvalidArgument("the VFH normal radius must be a number above 0");
  }
  if (!(std::isfinite(viewpoint_distance) && viewpoint_distance > 0)) {
    return InvalidArgument("the VFH viewpoint distance must be a number above 0");
  }
  return Status::Ok();
}

}  // namespace orthonet
