// Header-only helpers for ROS nodes: wrap what a camera driver publishes into the wire
// PointCloud without converting it (the daemon back-projects and decodes). They take any type
// with the fields of sensor_msgs/PointCloud2, Image and CameraInfo, so the same code serves
// ROS 1 (sensor_msgs::PointCloud2, CameraInfo::K) and ROS 2 (sensor_msgs::msg::PointCloud2,
// CameraInfo::k); the client library itself does not depend on ROS.
#pragma once

#include <string>

#include "orthonet/v1/orthonet.pb.h"

namespace orthonet {

template <typename PointCloud2Msg>
v1::PointCloud CloudFromRosPointCloud2(const PointCloud2Msg& msg) {
  v1::PointCloud out;
  out.set_frame_id(msg.header.frame_id);
  v1::PointCloud2* pc2 = out.mutable_point_cloud2();
  pc2->set_height(msg.height);
  pc2->set_width(msg.width);
  for (const auto& f : msg.fields) {
    v1::PointField* field = pc2->add_fields();
    field->set_name(f.name);
    field->set_offset(f.offset);
    field->set_datatype(f.datatype);
    field->set_count(f.count);
  }
  pc2->set_is_bigendian(msg.is_bigendian);
  pc2->set_point_step(msg.point_step);
  pc2->set_row_step(msg.row_step);
  pc2->set_data(std::string(msg.data.begin(), msg.data.end()));
  pc2->set_is_dense(msg.is_dense);
  return out;
}

// A depth image (16UC1 millimetres or 32FC1 metres) with its camera's intrinsics. `mask`: empty,
// or one byte per pixel, non-zero = the object's pixels.
template <typename ImageMsg, typename CameraInfoMsg>
v1::PointCloud CloudFromRosDepthImage(const ImageMsg& image, const CameraInfoMsg& info,
                                      const std::string& mask = {}) {
  v1::PointCloud out;
  out.set_frame_id(image.header.frame_id);
  v1::DepthImage* depth = out.mutable_depth();
  depth->set_width(image.width);
  depth->set_height(image.height);
  depth->set_encoding(image.encoding);
  depth->set_is_bigendian(image.is_bigendian);
  depth->set_step(image.step);
  depth->set_data(std::string(image.data.begin(), image.data.end()));
  const auto& k = [&]() -> const auto& {
    if constexpr (requires { info.K; }) {
      return info.K;  // ROS 1
    } else {
      return info.k;  // ROS 2
    }
  }
  ();
  depth->set_fx(k[0]);
  depth->set_fy(k[4]);
  depth->set_cx(k[2]);
  depth->set_cy(k[5]);
  depth->set_mask(mask);
  return out;
}

}  // namespace orthonet
