#include "orthonet/core/sensors/point_cloud2.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstring>

namespace orthonet {
namespace {

std::size_t TypeSize(std::uint8_t datatype) {
  switch (datatype) {
    case PointCloud2Field::kInt8:
    case PointCloud2Field::kUint8:
      return 1;
    case PointCloud2Field::kInt16:
    case PointCloud2Field::kUint16:
      return 2;
    case PointCloud2Field::kInt32:
    case PointCloud2Field::kUint32:
    case PointCloud2Field::kFloat32:
      return 4;
    case PointCloud2Field::kFloat64:
      return 8;
    default:
      return 0;
  }
}

const PointCloud2Field* Find(const PointCloud2Layout& cloud, std::string_view name) {
  for (const auto& f : cloud.fields) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

template <typename Point>
void Append(const pcl::PCLPointCloud2& msg, bool keep_invalid, PointCloud& out) {
  pcl::PointCloud<Point> points;
  pcl::fromPCLPointCloud2(msg, points);
  out.points.reserve(points.size());
  for (const Point& p : points) {
    if (!keep_invalid && !(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) {
      continue;
    }
    out.points.emplace_back(p.x, p.y, p.z);
    if constexpr (std::is_same_v<Point, pcl::PointXYZRGB>) out.rgb.push_back({p.r, p.g, p.b});
  }
}

}  // namespace

StatusOr<PointCloud> CloudFromPointCloud2(const PointCloud2Layout& cloud, std::size_t max_points,
                                          bool organized) {
  const std::size_t points = std::size_t{cloud.width} * cloud.height;
  if (points == 0) return InvalidArgument("point_cloud2 has no points; set width and height");
  if (points > max_points) {
    return InvalidArgument("point_cloud2 has " + std::to_string(points) + " points; at most " +
                           std::to_string(max_points) + " are accepted");
  }
  if (cloud.is_bigendian) {
    return InvalidArgument(
        "point_cloud2 is big-endian; send it little-endian (as ROS drivers on x86 and ARM do)");
  }
  for (const auto& f : cloud.fields) {
    const std::size_t size = TypeSize(f.datatype);
    if (size == 0) {
      return InvalidArgument("point_cloud2 field '" + f.name + "' has datatype " +
                             std::to_string(f.datatype) + "; sensor_msgs/PointField's are 1 to 8");
    }
    if (std::size_t{f.offset} + size * std::max<std::uint32_t>(f.count, 1) > cloud.point_step) {
      return InvalidArgument("point_cloud2 field '" + f.name + "' at offset " +
                             std::to_string(f.offset) + " does not fit in point_step " +
                             std::to_string(cloud.point_step));
    }
  }
  for (const char* axis : {"x", "y", "z"}) {
    const PointCloud2Field* f = Find(cloud, axis);
    if (!f) return InvalidArgument(std::string("point_cloud2 has no '") + axis + "' field");
    if (f->datatype != PointCloud2Field::kFloat32) {
      return InvalidArgument(std::string("point_cloud2 field '") + axis + "' has datatype " +
                             std::to_string(f->datatype) + "; x, y and z must be FLOAT32 (7)");
    }
  }
  if (std::size_t{cloud.row_step} < std::size_t{cloud.point_step} * cloud.width) {
    return InvalidArgument("point_cloud2 row_step " + std::to_string(cloud.row_step) +
                           " is shorter than width x point_step (" + std::to_string(cloud.width) +
                           " x " + std::to_string(cloud.point_step) + ")");
  }
  if (cloud.data.size() != std::size_t{cloud.row_step} * cloud.height) {
    return InvalidArgument("point_cloud2 data has " + std::to_string(cloud.data.size()) +
                           " bytes; " + std::to_string(cloud.height) + " rows of row_step " +
                           std::to_string(cloud.row_step) + " need " +
                           std::to_string(std::size_t{cloud.row_step} * cloud.height));
  }

  // PCL's own PointCloud2 and its field mapping do the rest.
  pcl::PCLPointCloud2 msg;
  msg.height = cloud.height;
  msg.width = cloud.width;
  msg.is_bigendian = false;
  msg.point_step = cloud.point_step;
  msg.row_step = cloud.row_step;
  msg.is_dense = cloud.is_dense;
  msg.data.assign(cloud.data.begin(), cloud.data.end());
  const PointCloud2Field* colour = Find(cloud, "rgb");
  if (!colour) colour = Find(cloud, "rgba");
  const bool rgb = colour && (colour->datatype == PointCloud2Field::kFloat32 ||
                              colour->datatype == PointCloud2Field::kUint32);
  for (const auto& f : cloud.fields) {
    pcl::PCLPointField pf;
    // PCL maps a packed colour by the name "rgb" (it also accepts "rgba" for PointXYZRGBA only).
    pf.name = (rgb && &f == colour) ? "rgb" : f.name;
    pf.offset = f.offset;
    // PCL's "rgb" is FLOAT32 by convention; a UINT32 holds the same bytes.
    pf.datatype = (rgb && &f == colour) ? std::uint8_t{pcl::PCLPointField::FLOAT32} : f.datatype;
    pf.count = std::max<std::uint32_t>(f.count, 1);
    msg.fields.push_back(pf);
  }
  PointCloud out;
  const bool keep = organized && cloud.height > 1;
  if (keep) {
    out.width = cloud.width;
    out.height = cloud.height;
  }
  if (rgb) {
    Append<pcl::PointXYZRGB>(msg, keep, out);
  } else {
    Append<pcl::PointXYZ>(msg, keep, out);
  }
  return out;
}

}  // namespace orthonet
