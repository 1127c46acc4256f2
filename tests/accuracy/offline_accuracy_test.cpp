// Accuracy floors on the shared ModelNet10 (offline 1-NN protocol), measured when each test was
// written. They catch a broken frame, renderer, encoder or classifier, not a 1-point drift.
#include <gtest/gtest.h>

#include "manifest.h"
#include "offline_evaluation.h"
#include "orthonet/core/encoders/cnn_encoder.h"
#include "orthonet/core/encoders/good_descriptor.h"
#include "shared_data.h"

namespace orthonet {
namespace {

std::vector<ManifestEntry> ModelNet10() {
  auto m = ReadManifest(testing::ModelNetPath("manifest.csv"));
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return m.ok() ? std::move(m).value() : std::vector<ManifestEntry>{};
}

TEST(OfflineAccuracy, GoodOnTheFullOfficialSplit) {
  const auto manifest = ModelNet10();
  ASSERT_EQ(manifest.size(), 4899u);
  GoodEncoder good{GoodOptions{}};
  OfflineOptions o;
  o.progress = false;
  StatusOr<OfflineResult> r = RunOffline(manifest, good, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->train, 3991u);
  EXPECT_EQ(r->test, 908u);
  // Measured: AIA 0.7654, ACA 0.7560 (5 bins, per-axis sign rule, chi2).
  EXPECT_GE(r->configs[0].aia, 0.74);
  EXPECT_GE(r->configs[0].aca, 0.73);
}

// Leave-one-out on train never lets an object find itself (that would be AIA 1.0 at k = 1), and
// the two vote rules agree at k = 1, where both are the nearest-view rule.
TEST(OfflineAccuracy, LeaveOneOutOnTrainAndTheLocalMeanVote) {
  GoodEncoder good{GoodOptions{}};
  OfflineOptions o;
  o.progress = false;
  o.ks = {1, 3};
  o.votes = {VoteRule::kMajority, VoteRule::kLocalMean};
  o.leave_one_out = true;
  StatusOr<OfflineResult> r = RunOffline(ModelNet10(), good, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->configs.size(), 4u);  // majority k 1, 3; local-mean k 1, 3
  const ConfigResult &m1 = r->configs[0], &m3 = r->configs[1], &l1 = r->configs[2],
                     &l3 = r->configs[3];
  EXPECT_EQ(m3.vote, "majority");
  EXPECT_EQ(l3.vote, "local-mean");
  EXPECT_EQ(l3.k, 3u);
  EXPECT_EQ(m1.correct, l1.correct);
  EXPECT_EQ(m1.loo_aia, l1.loo_aia);
  // Measured: leave-one-out AIA 0.8494 (k = 1), 0.8454 (majority 3), 0.8474 (local mean 3); test
  // AIA 0.7654, 0.7511, 0.7676.
  EXPECT_GT(m1.loo_aia, 0.82);
  EXPECT_LT(m1.loo_aia, 0.95);
  EXPECT_GE(l3.aia, 0.74);
  EXPECT_NE(m3.correct, l3.correct);  // the rules differ once k > 1
}

TEST(OfflineAccuracy, MobileNetOnTwentyObjectsPerCategory) {
  CnnOptions c;
  c.model_path = testing::SharedPath("models/mobilenetv2-12-int8-dequant-f32.onnx");
  StatusOr<std::unique_ptr<CnnEncoder>> cnn = CnnEncoder::Load(c);
  ASSERT_TRUE(cnn.ok()) << cnn.status().ToString();
  OfflineOptions o;
  o.progress = false;
  o.limit_per_class = 20;
  StatusOr<OfflineResult> r = RunOffline(ModelNet10(), **cnn, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->train, 200u);
  EXPECT_EQ(r->test, 200u);
  // Measured: AIA 0.740 with the default configuration (density images, 150 px, a 0.24 margin,
  // concatenated views, chi2); 0.685 with the former 2-pixel margin, 0.655 with the paper's depth
  // images and max pooling. The floor sits above 0.685 so that losing the margin fails.
  EXPECT_GE(r->configs[0].aia, 0.71);
}

}  // namespace
}  // namespace orthonet
