#include "proto_convert.h"

#include <cmath>

#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/sensors/depth_image.h"
#include "orthonet/core/sensors/point_cloud2.h"

namespace orthonet {
namespace {

void Set(const Eigen::Vector3d& v, v1::Vector3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

StatusOr<PointCloud> DepthFromProto(const v1::DepthImage& msg, bool organized) {
  DepthImage image;
  image.width = msg.width();
  image.height = msg.height();
  image.encoding = msg.encoding();
  image.is_bigendian = msg.is_bigendian();
  image.step = msg.step();
  image.data = msg.data();
  image.fx = msg.fx();
  image.fy = msg.fy();
  image.cx = msg.cx();
  image.cy = msg.cy();
  image.crop_x = msg.crop_x();
  image.crop_y = msg.crop_y();
  image.mask = msg.mask();
  image.rgb = msg.rgb();
  image.min_depth = msg.min_depth();
  image.max_depth = msg.max_depth();
  return CloudFromDepthImage(image, 16'000'000, organized);
}

StatusOr<PointCloud> PointCloud2FromProto(const v1::PointCloud2& msg, bool organized) {
  PointCloud2Layout layout;
  layout.height = msg.height();
  layout.width = msg.width();
  for (const v1::PointField& f : msg.fields()) {
    if (f.datatype() > 255) {
      return InvalidArgument("point_cloud2 field '" + f.name() + "' has datatype " +
                             std::to_string(f.datatype()) +
                             "; sensor_msgs/PointField's are 1 to 8");
    }
    layout.fields.push_back(
        {f.name(), f.offset(), static_cast<std::uint8_t>(f.datatype()), f.count()});
  }
  layout.is_bigendian = msg.is_bigendian();
  layout.point_step = msg.point_step();
  layout.row_step = msg.row_step();
  layout.data = msg.data();
  layout.is_dense = msg.is_dense();
  return CloudFromPointCloud2(layout, 16'000'000, organized);
}

}  // namespace

StatusOr<PointCloud> CloudFromProto(const v1::PointCloud& msg, bool organized) {
  const bool has_xyz = msg.xyz_size() > 0, has_pcd = !msg.pcd().empty();
  const bool has_depth = msg.has_depth(), has_pc2 = msg.has_point_cloud2();
  if (has_xyz + has_pcd + has_depth + has_pc2 > 1) {
    return InvalidArgument(
        "cloud has more than one of xyz, pcd, depth and point_cloud2 set; send one of them");
  }
  if ((has_depth || has_pc2) && !msg.rgb().empty()) {
    return InvalidArgument(
        "rgb is only read with xyz; a depth image has its own rgb, a point_cloud2 its rgb field");
  }
  PointCloud cloud;
  if (has_depth || has_pc2) {
    StatusOr<PointCloud> decoded = has_depth ? DepthFromProto(msg.depth(), organized)
                                             : PointCloud2FromProto(msg.point_cloud2(), organized);
    if (!decoded.ok()) return decoded.status();
    cloud = std::move(decoded).value();
  } else if (has_pcd) {
    if (!msg.rgb().empty()) {
      return InvalidArgument("rgb is only read with xyz; a PCD file carries its own colour fields");
    }
    StatusOr<PointCloud> decoded = DecodePcd(msg.pcd());
    if (!decoded.ok()) return decoded.status();
    cloud = std::move(decoded).value();
  } else {
    if (msg.xyz_size() % 3 != 0) {
      return InvalidArgument("xyz has " + std::to_string(msg.xyz_size()) +
                             " values, not a multiple of 3 (x, y, z per point)");
    }
    cloud = CloudFromXyz(msg.xyz().data(), static_cast<std::size_t>(msg.xyz_size()));
    const std::string& rgb = msg.rgb();
    if (!rgb.empty()) {
      if (rgb.size() != cloud.size() * 3) {
        return InvalidArgument("rgb has " + std::to_string(rgb.size()) + " bytes for " +
                               std::to_string(cloud.size()) +
                               " points; send 3 bytes (r, g, b) per point or none");
      }
      cloud.rgb.resize(cloud.size());
      for (std::size_t i = 0; i < cloud.size(); ++i) {
        for (int k = 0; k < 3; ++k) cloud.rgb[i][k] = static_cast<std::uint8_t>(rgb[3 * i + k]);
      }
    }
  }
  cloud.frame_id = msg.frame_id();
  return cloud;
}

void FillPose(const ReferenceFrame& frame, const std::string& frame_id, v1::Pose* pose) {
  Set(frame.origin, pose->mutable_position());
  Eigen::Quaterniond q = frame.orientation();
  // q and -q are the same rotation: report the one with w >= 0 (and no negative zeros).
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  q.coeffs() += Eigen::Vector4d::Zero();
  pose->mutable_orientation()->set_x(q.x());
  pose->mutable_orientation()->set_y(q.y());
  pose->mutable_orientation()->set_z(q.z());
  pose->mutable_orientation()->set_w(q.w());
  Set(frame.size(), pose->mutable_size());
  Set(frame.box_center(), pose->mutable_box_center());
  pose->set_frame_id(frame_id);
}

StatusOr<SceneOptions> SceneOptionsFromProto(const v1::SceneOptions& msg,
                                             const SceneOptions& configured) {
  SceneOptions o = configured;
  auto finite = [](float v) { return std::isfinite(v) && v >= 0; };
  if (msg.max_objects() > 0) {
    if (msg.max_objects() > configured.max_objects) {
      return InvalidArgument(
          "options.max_objects is " + std::to_string(msg.max_objects()) +
          "; at most scene_max_objects = " + std::to_string(configured.max_objects));
    }
    o.max_objects = msg.max_objects();
  }
  if (!finite(msg.min_object_size()) || !finite(msg.max_object_size())) {
    return InvalidArgument("options.min_object_size and max_object_size must be >= 0 (0: config)");
  }
  if (msg.min_object_size() > 0) o.min_object_size = msg.min_object_size();
  if (msg.max_object_size() > 0) o.max_object_size = msg.max_object_size();
  if (o.min_object_size >= o.max_object_size) {
    return InvalidArgument("options: min_object_size must be below max_object_size");
  }
  if (msg.min_object_points() > 0) o.min_object_points = msg.min_object_points();
  if (o.min_object_points > o.max_object_points) {
    return InvalidArgument("options.min_object_points is above scene_max_object_points");
  }
  if (msg.has_roi_min() != msg.has_roi_max()) {
    return InvalidArgument("options: give both roi_min and roi_max, or neither");
  }
  if (msg.has_roi_min()) {
    const Eigen::Vector3f lo(static_cast<float>(msg.roi_min().x()),
                             static_cast<float>(msg.roi_min().y()),
                             static_cast<float>(msg.roi_min().z()));
    const Eigen::Vector3f hi(static_cast<float>(msg.roi_max().x()),
                             static_cast<float>(msg.roi_max().y()),
                             static_cast<float>(msg.roi_max().z()));
    if (!lo.allFinite() || !hi.allFinite() || !(lo.array() <= hi.array()).all()) {
      return InvalidArgument("options: the region of interest needs finite roi_min <= roi_max");
    }
    o.roi_min = lo;
    o.roi_max = hi;
  }
  if (msg.has_plane()) {
    const Eigen::Vector4f p(msg.plane().a(), msg.plane().b(), msg.plane().c(), msg.plane().d());
    if (!p.allFinite() || p.head<3>().norm() == 0) {
      return InvalidArgument("options.plane needs a finite, non-zero normal (a, b, c)");
    }
    o.plane = p;
  }
  return o;
}

void FillPlane(const Eigen::Vector4f& plane, v1::Plane* out) {
  out->set_a(plane[0]);
  out->set_b(plane[1]);
  out->set_c(plane[2]);
  out->set_d(plane[3]);
}

}  // namespace orthonet
