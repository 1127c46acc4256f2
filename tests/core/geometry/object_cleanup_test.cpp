#include "orthonet/core/geometry/object_cleanup.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <tuple>

#include "modelnet_pcd.h"
#include "orthonet/core/geometry/prepared_object.h"

namespace orthonet {
namespace {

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
  const PointCloud chair = testing::LoadModelNetPcd("chair/test/chair_0890.pcd");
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
  const PointCloud sent =
      WithStrayPoints(testing::LoadModelNetPcd("chair/test/chair_0890.pcd"), 31, 7);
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

// The cluster step by its definition, point pair by point pair: the spacing is the median
// distance of a point to its 8th nearest other point, two points nearer than tolerance x spacing
// are in one cluster (squared distances summed in float and compared with the square of the
// tolerance rounded to float, as pcl::EuclideanClusterExtraction and its radius search do), and
// the largest cluster is kept with every cluster of
// at least keep_fraction of its size, in the cloud's order.
std::vector<std::size_t> ClustersByDefinition(const PointCloud& c, double tolerance,
                                              double keep_fraction) {
  const std::size_t n = c.size();
  auto squared = [&](std::size_t a, std::size_t b) {
    float sum = 0;
    for (int d = 0; d < 3; ++d) {
      const float diff = c.points[a][d] - c.points[b][d];
      sum += diff * diff;
    }
    return sum;
  };
  std::vector<float> kth;
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<float> sq;
    for (std::size_t j = 0; j < n; ++j) sq.push_back(squared(i, j));
    std::nth_element(sq.begin(), sq.begin() + 8, sq.end());  // [0] is the point itself
    kth.push_back(std::sqrt(sq[8]));
  }
  std::nth_element(kth.begin(), kth.begin() + static_cast<std::ptrdiff_t>(n / 2), kth.end());
  const auto radius = static_cast<float>(tolerance * kth[n / 2]);  // PCL's float tolerance
  const auto within = static_cast<float>(static_cast<double>(radius) * radius);
  std::vector<std::size_t> cluster(n, n);
  std::vector<std::size_t> size;
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (cluster[seed] != n) continue;
    std::vector<std::size_t> todo{seed};
    cluster[seed] = size.size();
    size.push_back(1);
    while (!todo.empty()) {
      const std::size_t a = todo.back();
      todo.pop_back();
      for (std::size_t b = 0; b < n; ++b) {
        if (cluster[b] == n && squared(a, b) < within) {
          cluster[b] = cluster[seed];
          ++size.back();
          todo.push_back(b);
        }
      }
    }
  }
  const double largest = static_cast<double>(*std::max_element(size.begin(), size.end()));
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < n; ++i) {
    if (static_cast<double>(size[cluster[i]]) >= keep_fraction * largest) keep.push_back(i);
  }
  return keep;
}

// Every 4th point: a sparse sampling that leaves an object's parts apart.
PointCloud Thinned(const PointCloud& c) {
  PointCloud out;
  for (std::size_t i = 0; i < c.size(); i += 4) out.points.push_back(c.points[i]);
  return out;
}

// Blobs of points at random places and spreads, with points scattered among them.
PointCloud Blobs(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> place(0, 1), spread(0.01f, 0.08f);
  PointCloud c;
  for (int blob = 0; blob < 6; ++blob) {
    const Eigen::Vector3f centre(place(rng), place(rng), place(rng));
    std::normal_distribution<float> around(0, spread(rng));
    const int points = 20 + static_cast<int>(place(rng) * 200);
    for (int i = 0; i < points; ++i) {
      c.points.push_back(centre + Eigen::Vector3f(around(rng), around(rng), around(rng)));
    }
  }
  for (int i = 0; i < 30; ++i) c.points.emplace_back(place(rng), place(rng), place(rng));
  return c;
}

// A coarse sheet (20 x 20 points 1 apart) and a fine one (10 x 10 points 0.25 apart) 2 above it:
// each point's 8 nearest lie in its own sheet, yet at the coarse sheet's spacing (the median,
// sqrt 2) and tolerance 2 the two are one cluster (2 < 2.83).
PointCloud TwoSheets() {
  PointCloud c;
  for (int i = 0; i < 400; ++i) c.points.emplace_back(i % 20, i / 20, 0);
  for (int i = 0; i < 100; ++i)
    c.points.emplace_back(8 + 0.25f * (i % 10), 8 + 0.25f * (i / 10), 2);
  return c;
}

TEST(ObjectCleanup, KeepsTheClustersThatTheirDefinitionGives) {
  std::vector<std::pair<std::string, PointCloud>> clouds = {
      {"chair with stray points",
       WithStrayPoints(testing::LoadModelNetPcd("chair/test/chair_0890.pcd"), 31, 7)},
      {"thinned chair", Thinned(testing::LoadModelNetPcd("chair/test/chair_0890.pcd"))},
      {"thinned desk", Thinned(testing::LoadModelNetPcd("desk/test/desk_0201.pcd"))},
      {"thinned table", Thinned(testing::LoadModelNetPcd("table/test/table_0393.pcd"))},
      {"thinned bed",
       WithStrayPoints(Thinned(testing::LoadModelNetPcd("bed/test/bed_0516.pcd")), 12, 3)},
      {"two sheets", TwoSheets()}};
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    clouds.emplace_back("blobs " + std::to_string(seed), Blobs(seed));
  }
  std::size_t cases_that_removed = 0;
  for (const auto& [name, cloud] : clouds) {
    for (const double tolerance : {1.0, 1.5, 2.0, 3.0}) {
      for (const double keep_fraction : {0.01, 0.3}) {
        CleanupOptions o;
        o.cluster_tolerance = tolerance;
        o.cluster_keep_fraction = keep_fraction;
        const std::vector<std::size_t> keep = ClustersByDefinition(cloud, tolerance, keep_fraction);
        PointCloud expected;
        for (std::size_t i : keep) expected.points.push_back(cloud.points[i]);
        if (keep.size() < 3) expected = cloud;  // a step that would leave too few is skipped
        const PointCloud cleaned = CleanObjectCloud(cloud, o, 3);
        EXPECT_EQ(cleaned.points, expected.points)
            << name << ", tolerance " << tolerance << ", keep " << keep_fraction << ": "
            << cleaned.size() << " points kept, " << expected.size() << " by the definition";
        if (expected.size() < cloud.size()) ++cases_that_removed;
      }
    }
  }
  // The clouds must exercise the merging of groups, not only clouds of one piece.
  EXPECT_GE(cases_that_removed, 30u);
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
  const PointCloud chair = testing::LoadModelNetPcd("chair/test/chair_0890.pcd");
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
  const PointCloud sent =
      WithStrayPoints(testing::LoadModelNetPcd("chair/test/chair_0890.pcd"), 31, 7);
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
