// Clouds in the layout of ROS's sensor_msgs/PointCloud2 (ROS 1 and ROS 2 alike), so that a node
// forwards what its camera driver publishes without converting it: named fields at byte offsets
// within each point, points of point_step bytes, rows of row_step bytes.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "orthonet/core/geometry/cloud.h"
#include "orthonet/core/status.h"

namespace orthonet {

struct PointCloud2Field {
  // sensor_msgs/PointField datatypes.
  enum Type : std::uint8_t {
    kInt8 = 1,
    kUint8 = 2,
    kInt16 = 3,
    kUint16 = 4,
    kInt32 = 5,
    kUint32 = 6,
    kFloat32 = 7,
    kFloat64 = 8,
  };
  std::string name;
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;
  std::uint32_t count = 1;
};

struct PointCloud2Layout {
  std::uint32_t height = 0, width = 0;  // height 1: unorganized
  std::vector<PointCloud2Field> fields;
  bool is_bigendian = false;
  std::uint32_t point_step = 0, row_step = 0;
  std::string_view data;  // not owned
  bool is_dense = false;
};

// The points with finite x, y, z (an organized cloud's pixels without depth are NaN: dropped),
// with colour from an "rgb" or "rgba" field (FLOAT32 or UINT32 packed 0x00RRGGBB, as PCL and
// the ROS drivers write it) when there is one. Needs FLOAT32 x, y, z fields. INVALID_ARGUMENT,
// saying what to fix, for a layout that does not match its data or more than max_points points.
// `organized` (with height > 1): the NaN points are kept in place and the cloud keeps its width
// and height (a scene's pixels).
StatusOr<PointCloud> CloudFromPointCloud2(const PointCloud2Layout& cloud,
                                          std::size_t max_points = 16'000'000,
                                          bool organized = false);

}  // namespace orthonet
