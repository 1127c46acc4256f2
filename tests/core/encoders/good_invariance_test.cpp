// GOOD with orthonet's per-axis sign rule on real ModelNet10 objects: rotating, moving and scaling
// an object leaves its descriptor (nearly) unchanged, far closer to itself than to other objects.
#include <gtest/gtest.h>

#include "orthonet/core/encoders/good_descriptor.h"
#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/memory/distance.h"
#include "shared_data.h"
#include "transforms.h"

namespace orthonet {
namespace {

const char* kObjects[] = {"chair/test/chair_0890.pcd",     "table/test/table_0393.pcd",
                          "bathtub/test/bathtub_0107.pcd", "monitor/test/monitor_0466.pcd",
                          "toilet/test/toilet_0345.pcd",   "sofa/test/sofa_0681.pcd",
                          "bed/test/bed_0516.pcd",         "desk/test/desk_0201.pcd"};

TEST(GoodInvariance, TransformedObjectStaysNearestToItself) {
  GoodOptions options;  // defaults: 5 bins, per-axis sign rule
  std::vector<PointCloud> clouds;
  std::vector<std::vector<float>> descriptors;
  for (const char* rel : kObjects) {
    StatusOr<PointCloud> c = LoadPcdFile(testing::ModelNetPath(rel));
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    descriptors.push_back(ComputeGood(*c, options).descriptor);
    clouds.push_back(std::move(c).value());
  }
  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> scale(0.5, 2.0), shift(-50, 50);
  const std::size_t n = descriptors[0].size();
  for (std::size_t i = 0; i < clouds.size(); ++i) {
    // Nearest other object, for the yardstick.
    float nearest_other = 1e9f;
    for (std::size_t j = 0; j < clouds.size(); ++j) {
      if (j != i) {
        nearest_other = std::min(
            nearest_other, ChiSquaredDistance(descriptors[i].data(), descriptors[j].data(), n));
      }
    }
    for (int trial = 0; trial < 10; ++trial) {
      const PointCloud moved =
          testing::Transform(clouds[i], testing::RandomRotation(rng),
                             Eigen::Vector3d(shift(rng), shift(rng), shift(rng)), scale(rng));
      const std::vector<float> d = ComputeGood(moved, options).descriptor;
      const float self = ChiSquaredDistance(descriptors[i].data(), d.data(), n);
      EXPECT_LT(self, 0.1f * nearest_other) << kObjects[i] << " trial " << trial;
    }
  }
}

}  // namespace
}  // namespace orthonet
