#include "orthonet/core/geometry/object_cleanup.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <tuple>

#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/geometry/prepared_object.h"
#include "shared_data.h"

namespace orthonet {
namespace {

PointCloud Load(const std::string& relative) {
  StatusOr<PointCloud> c = LoadPcdFile(testing::ModelNetPath(relative));
  EXPECT_TRUE(c.ok()) << c.status().message();
  return c.ok() ? std::move(c).value() : PointCloud{};
}

using Key = std::tuple<float, float, float>;
std::set<Key> Keys(const PointCloud& c) {
  std::set<Key> out;
  for (const auto& p : c.points) out.emplace(p.x(), p.y(), p.z());
  return out;
}

// A segmentation mask's leak: `count` points scattered in a box beside the object.
PointCloud WithStrayPoints(PointCloud cloud, std::size_t count, std::uint64_t seed) {
  Eigen::Vector3f lo = cloud.points.front(), hi = lo;
  for (const auto& p : cloud.points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3f size = hi - lo,
                        centre = 0.5f * (lo + hi) + Eigen::Vector3f(2.5f * size.x(), 0, 0);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-1.5f, 1.5f);
  for (std::size_t i = 0; i < count; ++i) {
    cloud.points.push_back(centre + Eigen::Vector3f(u(rng), u(rng), u(rng)).cwiseProduct(size));
  }
  return cloud;
}

TEST(ObjectCleanup, RemovesStrayPointsAndKeepsTheObject) {
  const PointCloud chair = Load("chair/test/chair_0890.pcd");
  const PointCloud sent = WithStrayPoints(chair, 31, 7);
  CleanupReport report;
  const PointCloud cleaned = CleanObjectCloud(sent, SensorCleanupDefaults(), 16, &report);
  const std::set<Key> object = Keys(chair);
  std::size_t stray_left = 0, object_left = 0;
  for (const auto& p : cleaned.points) {
    (object.count({p.x(), p.y(), p.z()}) ? object_left : stray_left)++;
  }
  EXPECT_EQ(stray_left, 0u);
  EXPECT_GE(object_left, chair.size() * 95 / 100);
  EXPECT_EQ(report.received, sent.size());
  EXPECT_EQ(report.after_clusters, cleaned.size());
}

TEST(ObjectCleanup, OffLeavesTheCloudAlone) {
  const PointCloud sent = WithStrayPoints(Load("chair/test/chair_0890.pcd"), 31, 7);
  const PointCloud out = CleanObjectCloud(sent, CleanupOptions{}, 16);
  EXPECT_EQ(out.points, sent.points);
}

TEST(ObjectCleanup, DownsamplesADenseCloudToAboutTheTarget) {
  // A dense crop: 60,000 points on the faces of a 30 x 20 x 10 cm box, with colours.
  PointCloud dense;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> u(0, 1);
  for (int i = 0; i < 60000; ++i) {
    Eigen::Vector3f p(0.3f * u(rng), 0.2f * u(rng), 0.1f * u(rng));
    p[i % 3] = (i / 3) % 2 ? std::array<float, 3>{0.3f, 0.2f, 0.1f}[i % 3] : 0.0f;
    dense.points.push_back(p);
    dense.rgb.push_back({static_cast<std::uint8_t>(i % 256), 10, 20});
  }
  CleanupOptions o;
  o.max_points = 4096;
  const PointCloud out = CleanObjectCloud(dense, o, 16);
  EXPECT_LE(out.size(), 4096u);
  EXPECT_GE(out.size(), 4096u * 6 / 10);
  EXPECT_EQ(out.rgb.size(), out.size());
}

TEST(ObjectCleanup, NeverLeavesFewerThanTheMinimum) {
  // Sixteen points in two far groups of eight: keeping the main cluster would leave 8 < 16.
  PointCloud c;
  for (int i = 0; i < 8; ++i) c.points.emplace_back(i * 0.01f, (i % 2) * 0.01f, (i % 3) * 0.01f);
  for (int i = 0; i < 8; ++i)
    c.points.emplace_back(5 + i * 0.01f, (i % 2) * 0.01f, (i % 3) * 0.01f);
  CleanupOptions o = SensorCleanupDefaults();
  o.cluster_keep_fraction = 1.0;
  EXPECT_EQ(CleanObjectCloud(c, o, 16).size(), 16u);
}

// A wall seen by a depth sensor: points on a plane, 4 mm of noise across it, colours.
PointCloud NoisyWall(std::uint64_t seed) {
  PointCloud wall;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0, 0.3f);
  std::normal_distribution<float> noise(0, 0.004f);
  for (int i = 0; i < 2000; ++i) {
    wall.points.emplace_back(u(rng), u(rng), noise(rng));
    wall.rgb.push_back({static_cast<std::uint8_t>(i % 256), 1, 2});
  }
  return wall;
}

double RmsAcross(const PointCloud& wall) {
  double sum = 0;
  for (const auto& p : wall.points) sum += double(p.z()) * p.z();
  return std::sqrt(sum / static_cast<double>(wall.size()));
}

TEST(ObjectCleanup, SmoothingTakesNoiseAcrossTheSurfaceOffAndKeepsEveryPoint) {
  const PointCloud sent = NoisyWall(5);
  CleanupOptions o;
  o.smoothing_radius = 2;
  CleanupReport report;
  const PointCloud out = CleanObjectCloud(sent, o, 16, &report);
  EXPECT_TRUE(report.smoothed);
  ASSERT_EQ(out.size(), sent.size());
  EXPECT_EQ(out.rgb, sent.rgb);
  EXPECT_LT(RmsAcross(out), 0.5 * RmsAcross(sent)) << "before " << RmsAcross(sent);
  // Each point moves across the wall, not along it: it stays where it was sent.
  double along = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    along = std::max(along, double((out.points[i] - sent.points[i]).head<2>().norm()));
  }
  EXPECT_LT(along, 0.004);
  // The same cloud smooths the same way (Teach and Recognize of one view must agree).
  EXPECT_EQ(CleanObjectCloud(sent, o, 16).points, out.points);
}

TEST(ObjectCleanup, SmoothingBringsANoisyModelCloserToItsSurface) {
  const PointCloud chair = Load("chair/test/chair_0890.pcd");
  Eigen::Vector3f lo = chair.points.front(), hi = lo;
  for (const auto& p : chair.points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  std::mt19937_64 rng(11);
  std::normal_distribution<float> noise(0, 0.01f * (hi - lo).norm());
  PointCloud noisy = chair;
  for (auto& p : noisy.points) p += Eigen::Vector3f(noise(rng), noise(rng), noise(rng));
  CleanupOptions o;
  o.smoothing_radius = 2;
  const PointCloud out = CleanObjectCloud(noisy, o, 16);
  ASSERT_EQ(out.size(), chair.size());
  double before = 0, after = 0;
  for (std::size_t i = 0; i < chair.size(); ++i) {
    before += (noisy.points[i] - chair.points[i]).norm();
    after += (out.points[i] - chair.points[i]).norm();
  }
  EXPECT_LT(after, 0.95 * before);
}

TEST(ObjectCleanup, PreparedObjectKeepsTheCloudAsReceived) {
  const PointCloud sent = WithStrayPoints(Load("chair/test/chair_0890.pcd"), 31, 7);
  StatusOr<PreparedObject> o = PrepareObject(sent, ValidationLimits{}, SensorCleanupDefaults());
  ASSERT_TRUE(o.ok()) << o.status().message();
  EXPECT_EQ(o->as_received().points, sent.points);
  EXPECT_LT(o->cloud.size(), sent.size());
  EXPECT_EQ(o->local.size(), o->cloud.size());
}

TEST(ObjectCleanup, PreparedObjectKeepsASmoothedCloudAsReceivedToo) {
  const PointCloud sent = NoisyWall(6);
  CleanupOptions smooth;
  smooth.smoothing_radius = 2;
  StatusOr<PreparedObject> o = PrepareObject(sent, ValidationLimits{}, smooth);
  ASSERT_TRUE(o.ok()) << o.status().message();
  EXPECT_EQ(o->as_received().points, sent.points);  // what is stored, for --reencode
  ASSERT_EQ(o->cloud.size(), sent.size());
  EXPECT_NE(o->cloud.points, sent.points);  // what the frame and descriptor are made of
}

}  // namespace
}  // namespace orthonet
