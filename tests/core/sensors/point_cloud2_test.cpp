#include "orthonet/core/sensors/point_cloud2.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <limits>

namespace orthonet {
namespace {

using ::testing::HasSubstr;

// An organized 3 x 2 cloud of 20-byte points: x y z FLOAT32 at 0, 4, 8; intensity FLOAT32 at 12;
// rgb UINT32 at 16; the middle point of the first row without depth (NaN).
struct Organized {
  std::string data;
  PointCloud2Layout layout;
  Organized() {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (int v = 0; v < 2; ++v) {
      for (int u = 0; u < 3; ++u) {
        float p[4] = {0.1f * u, 0.2f * v, 1.0f + 0.01f * (u + 3 * v), 5.0f};
        if (v == 0 && u == 1) p[0] = p[1] = p[2] = nan;
        const std::uint32_t rgb = (10u * u) << 16 | (20u * v) << 8 | 30u;
        data.append(reinterpret_cast<const char*>(p), sizeof p);
        data.append(reinterpret_cast<const char*>(&rgb), 4);
      }
    }
    layout.height = 2;
    layout.width = 3;
    layout.fields = {{"x", 0, PointCloud2Field::kFloat32, 1},
                     {"y", 4, PointCloud2Field::kFloat32, 1},
                     {"z", 8, PointCloud2Field::kFloat32, 1},
                     {"intensity", 12, PointCloud2Field::kFloat32, 1},
                     {"rgb", 16, PointCloud2Field::kUint32, 1}};
    layout.point_step = 20;
    layout.row_step = 60;
    layout.data = data;
  }
};

TEST(PointCloud2, DecodesAnOrganizedCloudDroppingPointsWithoutDepth) {
  Organized o;
  StatusOr<PointCloud> c = CloudFromPointCloud2(o.layout);
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_EQ(c->size(), 5u);
  EXPECT_TRUE(c->points[1].isApprox(Eigen::Vector3f(0.2f, 0.0f, 1.02f)));
  EXPECT_TRUE(c->points[4].isApprox(Eigen::Vector3f(0.2f, 0.2f, 1.05f)));
  ASSERT_EQ(c->rgb.size(), 5u);
  EXPECT_EQ(c->rgb[4], (std::array<std::uint8_t, 3>{20, 20, 30}));
}

TEST(PointCloud2, PaddedRowsAndNoColour) {
  Organized o;
  std::string padded;
  for (int v = 0; v < 2; ++v) padded += o.data.substr(v * 60, 60) + std::string(4, '\0');
  PointCloud2Layout l = o.layout;
  l.fields.pop_back();
  l.row_step = 64;
  l.data = padded;
  StatusOr<PointCloud> c = CloudFromPointCloud2(l);
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->size(), 5u);
  EXPECT_TRUE(c->rgb.empty());
  EXPECT_TRUE(c->points[4].isApprox(Eigen::Vector3f(0.2f, 0.2f, 1.05f)));
}

TEST(PointCloud2, RefusesALayoutThatDoesNotMatchItsData) {
  auto refused = [](const PointCloud2Layout& l, const std::string& says) {
    StatusOr<PointCloud> c = CloudFromPointCloud2(l);
    ASSERT_FALSE(c.ok());
    EXPECT_EQ(c.status().code(), StatusCode::kInvalidArgument);
    EXPECT_THAT(c.status().message(), HasSubstr(says));
  };
  Organized o;
  PointCloud2Layout l = o.layout;
  l.width = 0;
  refused(l, "no points");
  l = o.layout;
  l.is_bigendian = true;
  refused(l, "big-endian");
  l = o.layout;
  l.fields[2].name = "depth";
  refused(l, "no 'z' field");
  l = o.layout;
  l.fields[1].datatype = PointCloud2Field::kFloat64;
  refused(l, "FLOAT32");
  l = o.layout;
  l.fields[3].datatype = 9;
  refused(l, "datatype 9");
  l = o.layout;
  l.fields[4].offset = 18;
  refused(l, "does not fit in point_step");
  l = o.layout;
  l.row_step = 40;
  refused(l, "row_step");
  l = o.layout;
  l.data = l.data.substr(0, 100);
  refused(l, "need 120");
  EXPECT_FALSE(CloudFromPointCloud2(o.layout, 5).ok());  // 6 points over a limit of 5
}

}  // namespace
}  // namespace orthonet
