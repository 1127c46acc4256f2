#include "orthonet/core/sensors/depth_image.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

namespace orthonet {
namespace {

using ::testing::HasSubstr;

std::string Bytes(const void* p, std::size_t n) {
  return std::string(static_cast<const char*>(p), n);
}

// A 4 x 3 image: pixel (u, v) has depth 1000 + 100 v + 10 u mm, except (1, 1), which has none.
struct Image {
  std::vector<std::uint16_t> mm;
  std::string data;
  DepthImage image;
  Image() {
    for (int v = 0; v < 3; ++v) {
      for (int u = 0; u < 4; ++u) mm.push_back(static_cast<std::uint16_t>(1000 + 100 * v + 10 * u));
    }
    mm[1 * 4 + 1] = 0;
    data = Bytes(mm.data(), mm.size() * 2);
    image.width = 4;
    image.height = 3;
    image.encoding = "16UC1";
    image.data = data;
    image.fx = 500;
    image.fy = 400;
    image.cx = 1.5;
    image.cy = 1.0;
  }
};

TEST(DepthImage, BackProjectsEveryPixelWithDepthInTheOpticalFrame) {
  Image img;
  StatusOr<PointCloud> c = CloudFromDepthImage(img.image);
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_EQ(c->size(), 11u);  // 12 pixels, one without depth
  // Pixel (3, 2), the last: z = 1.23 m, x = (3 - 1.5) z / 500, y = (2 - 1) z / 400.
  const Eigen::Vector3f last = c->points.back();
  EXPECT_NEAR(last.z(), 1.23f, 1e-6);
  EXPECT_NEAR(last.x(), 1.5f * 1.23f / 500.0f, 1e-7);
  EXPECT_NEAR(last.y(), 1.0f * 1.23f / 400.0f, 1e-7);
  // x grows to the right, y downwards.
  EXPECT_LT(c->points.front().x(), 0.0f);
  EXPECT_LT(c->points.front().y(), 0.0f);
}

TEST(DepthImage, MetresAsFloatGiveTheSamePoints) {
  Image img;
  std::vector<float> m;
  for (std::uint16_t d : img.mm)
    m.push_back(d ? d * 0.001f : std::numeric_limits<float>::quiet_NaN());
  const std::string data = Bytes(m.data(), m.size() * 4);
  DepthImage f = img.image;
  f.encoding = "32FC1";
  f.data = data;
  StatusOr<PointCloud> a = CloudFromDepthImage(img.image), b = CloudFromDepthImage(f);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->size(), b->size());
  for (std::size_t i = 0; i < a->size(); ++i)
    EXPECT_TRUE(a->points[i].isApprox(b->points[i], 1e-6f));
}

TEST(DepthImage, ACropKeepsTheFullImagesIntrinsicsAndAMaskChoosesPixels) {
  Image img;
  StatusOr<PointCloud> full = CloudFromDepthImage(img.image);
  // The right half (u = 2, 3) as a crop of its own, with only its bottom row in the mask.
  std::vector<std::uint16_t> half;
  for (int v = 0; v < 3; ++v) {
    for (int u = 2; u < 4; ++u) half.push_back(img.mm[v * 4 + u]);
  }
  const std::string data = Bytes(half.data(), half.size() * 2);
  DepthImage crop = img.image;
  crop.width = 2;
  crop.data = data;
  crop.crop_x = 2;
  const std::string mask("\0\0\0\0\1\1", 6);
  crop.mask = mask;
  StatusOr<PointCloud> c = CloudFromDepthImage(crop);
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_EQ(c->size(), 2u);
  EXPECT_TRUE(c->points[0].isApprox(full->points[9]));
  EXPECT_TRUE(c->points[1].isApprox(full->points[10]));
}

TEST(DepthImage, PaddedBigEndianRowsWithColourAndADepthRange) {
  Image img;
  std::string data;
  for (int v = 0; v < 3; ++v) {
    for (int u = 0; u < 4; ++u) {
      const std::uint16_t d = img.mm[v * 4 + u];
      data.push_back(static_cast<char>(d >> 8));
      data.push_back(static_cast<char>(d & 0xff));
    }
    data.append(6, '\x55');  // padding to a step of 14
  }
  std::string rgb;
  for (int i = 0; i < 12; ++i) rgb.append({static_cast<char>(i), 7, 9});
  DepthImage big = img.image;
  big.is_bigendian = true;
  big.step = 14;
  big.data = data;
  big.rgb = rgb;
  big.max_depth = 1.15;
  StatusOr<PointCloud> c = CloudFromDepthImage(big);
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_EQ(c->size(), 7u);  // rows 0 and 1 (1.0x and 1.1x m), without (1, 1)
  ASSERT_EQ(c->rgb.size(), 7u);
  EXPECT_EQ(c->rgb[6][0], 7);  // pixel (3, 1) = index 7
  EXPECT_NEAR(c->points[6].z(), 1.13f, 1e-6);
}

TEST(DepthImage, RefusesWhatDoesNotFitWithAMessageThatSaysWhat) {
  Image img;
  auto refused = [](DepthImage d, const std::string& says) {
    StatusOr<PointCloud> c = CloudFromDepthImage(d);
    ASSERT_FALSE(c.ok());
    EXPECT_EQ(c.status().code(), StatusCode::kInvalidArgument);
    EXPECT_THAT(c.status().message(), HasSubstr(says));
  };
  DepthImage d = img.image;
  d.width = 0;
  refused(d, "no pixels");
  d = img.image;
  d.encoding = "bgr8";
  refused(d, "16UC1");
  d = img.image;
  d.data = d.data.substr(1);
  refused(d, "need 24");
  d = img.image;
  d.step = 4;
  refused(d, "shorter than a row");
  d = img.image;
  d.fy = std::numeric_limits<double>::quiet_NaN();
  refused(d, "focal lengths");
  d = img.image;
  d.mask = "\1";
  refused(d, "one byte per pixel");
  d = img.image;
  d.rgb = "abc";
  refused(d, "3 bytes");
  d = img.image;
  d.min_depth = 2;
  d.max_depth = 1;
  refused(d, "min <= max");
  EXPECT_FALSE(CloudFromDepthImage(img.image, 11).ok());  // 12 pixels over a limit of 11
}

}  // namespace
}  // namespace orthonet
