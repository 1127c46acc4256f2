// CloudFromPcl (client/include/orthonet/client/pcl_cloud.h): PCL clouds to the wire PointCloud.
#include "orthonet/client/pcl_cloud.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>
#include <pcl/point_types.h>

namespace orthonet {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

TEST(CloudFromPcl, CopiesPointsAndLeavesOutPixelsWithoutDepth) {
  pcl::PointCloud<pcl::PointXYZ> cloud(2, 2);  // organized, as a depth camera's
  cloud.header.frame_id = "camera_depth_optical_frame";
  cloud.at(0, 0) = {0.1f, 0.2f, 0.9f};
  cloud.at(1, 0) = {kNaN, kNaN, kNaN};
  cloud.at(0, 1) = {0.3f, kNaN, 1.0f};
  cloud.at(1, 1) = {-0.1f, 0.0f, 1.1f};
  const v1::PointCloud msg = CloudFromPcl(cloud);
  EXPECT_EQ(msg.frame_id(), "camera_depth_optical_frame");
  ASSERT_EQ(msg.xyz_size(), 6);
  EXPECT_FLOAT_EQ(msg.xyz(0), 0.1f);
  EXPECT_FLOAT_EQ(msg.xyz(2), 0.9f);
  EXPECT_FLOAT_EQ(msg.xyz(3), -0.1f);
  EXPECT_FLOAT_EQ(msg.xyz(5), 1.1f);
  EXPECT_TRUE(msg.rgb().empty());  // PointXYZ has no colour
}

TEST(CloudFromPcl, KeepsColourInStepWithThePoints) {
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  pcl::PointXYZRGB red, lost, blue;
  red.x = 0.0f, red.y = 0.0f, red.z = 1.0f, red.r = 255, red.g = 0, red.b = 0;
  lost.x = kNaN, lost.y = kNaN, lost.z = kNaN, lost.r = 0, lost.g = 255, lost.b = 0;
  blue.x = 0.1f, blue.y = 0.0f, blue.z = 1.0f, blue.r = 0, blue.g = 0, blue.b = 255;
  cloud.push_back(red);
  cloud.push_back(lost);
  cloud.push_back(blue);
  const v1::PointCloud msg = CloudFromPcl(cloud);
  ASSERT_EQ(msg.xyz_size(), 6);
  ASSERT_EQ(msg.rgb().size(), 6u);  // 3 bytes per kept point, the lost one's left out too
  EXPECT_EQ(static_cast<unsigned char>(msg.rgb()[0]), 255);
  EXPECT_EQ(static_cast<unsigned char>(msg.rgb()[3]), 0);
  EXPECT_EQ(static_cast<unsigned char>(msg.rgb()[5]), 255);
}

}  // namespace
}  // namespace orthonet
