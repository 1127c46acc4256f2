// GOOD against the author's own expected values for PCL's milk.pcd (shared/golden/good: PCL pull
// request #1907, 15 bins, threshold 0.0015). The author's sign rule reproduces them exactly.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "orthonet/core/encoders/good_descriptor.h"
#include "orthonet/core/geometry/pcd_decoder.h"
#include "shared_data.h"

namespace orthonet {
namespace {

class GoodGolden : public ::testing::Test {
 protected:
  void SetUp() override {
    std::ifstream in(testing::SharedPath("golden/good/expected.json"));
    ASSERT_TRUE(in) << "missing shared/golden/good/expected.json";
    golden_ = nlohmann::json::parse(in)["reference"]["cases"][0];
    StatusOr<PointCloud> cloud = LoadPcdFile(testing::SharedPath("golden/good/milk.pcd"));
    ASSERT_TRUE(cloud.ok()) << cloud.status().ToString();
    cloud_ = std::move(cloud).value();
    options_.bins = golden_["number_of_bins"];
    options_.sign_threshold = golden_["threshold"];
    options_.margin = 0.02f;
    options_.sign_rule = GoodSignRule::kAuthor;
  }
  nlohmann::json golden_;
  PointCloud cloud_;
  GoodOptions options_;
};

TEST_F(GoodGolden, ReadsAllPointsOfTheBinaryCompressedFile) { EXPECT_EQ(cloud_.size(), 13704u); }

TEST_F(GoodGolden, DescriptorMatchesTheAuthorsValues) {
  const GoodResult r = ComputeGood(cloud_, options_);
  const std::vector<float> expected = golden_["descriptor"];
  ASSERT_EQ(r.descriptor.size(), 675u);
  ASSERT_EQ(expected.size(), 675u);
  int mismatches = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    if (std::abs(r.descriptor[i] - expected[i]) > 1e-5f) {
      ++mismatches;
      ADD_FAILURE() << "bin " << i << ": " << r.descriptor[i] << " vs " << expected[i];
      if (mismatches > 10) break;
    }
  }
  EXPECT_EQ(mismatches, 0);
}

TEST_F(GoodGolden, FrameAndBoxMatchTheAuthorsValues) {
  const GoodResult r = ComputeGood(cloud_, options_);
  const auto& m = golden_["transformation"];
  for (int row = 0; row < 4; ++row) {
    for (int col = 0; col < 4; ++col) {
      EXPECT_NEAR(r.transform(row, col), m[row][col].get<float>(), 1e-5) << row << "," << col;
    }
  }
  for (int k = 0; k < 3; ++k) {
    // The author's final test allows 0.01; our float32 path matches to 1e-5.
    EXPECT_NEAR(r.bbox_center(k), golden_["bbox_center"][k].get<float>(), 1e-5);
    EXPECT_NEAR(r.bbox_dimensions(k), golden_["bbox_dimensions"][k].get<float>(), 1e-5);
  }
  EXPECT_EQ(r.view_order[0], "XoY");  // the author's screenshot: "the first plane is XoY"
  EXPECT_EQ(r.view_order[1], "YoZ");
  EXPECT_EQ(r.view_order[2], "XoZ");
}

TEST_F(GoodGolden, EachViewSumsToOne) {
  options_.sign_rule = GoodSignRule::kPerAxis;
  const GoodResult r = ComputeGood(cloud_, options_);
  for (int v = 0; v < 3; ++v) {
    double sum = 0;
    for (int i = 0; i < 225; ++i) sum += r.descriptor[static_cast<std::size_t>(v * 225 + i)];
    EXPECT_NEAR(sum, 1.0, 1e-5);
  }
}

}  // namespace
}  // namespace orthonet
