// The CNN encoder on the real ImageNet MobileNet-v2 from ../shared/models: feature size, batching,
// known ImageNet images, invariance of object descriptors on real ModelNet10 clouds.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <numeric>
#include <stop_token>

#include "orthonet/core/encoders/cnn_encoder.h"
#include "orthonet/core/encoders/good_descriptor.h"
#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/images/png.h"
#include "orthonet/core/memory/distance.h"
#include "shared_data.h"
#include "transforms.h"

namespace orthonet {
namespace {

CnnOptions DefaultOptions(int resolution = 150) {
  CnnOptions o;
  o.model_path = testing::SharedPath("models/mobilenetv2-12-int8-dequant-f32.onnx");
  o.render.resolution = resolution;
  return o;
}

std::unique_ptr<CnnEncoder> LoadOrDie(const CnnOptions& o) {
  StatusOr<std::unique_ptr<CnnEncoder>> e = CnnEncoder::Load(o);
  EXPECT_TRUE(e.ok()) << e.status().ToString();
  return e.ok() ? std::move(e).value() : nullptr;
}

PreparedObject Prepare(const std::string& rel,
                       const Eigen::Matrix3d& r = Eigen::Matrix3d::Identity(),
                       const Eigen::Vector3d& t = Eigen::Vector3d::Zero(), double s = 1.0) {
  StatusOr<PointCloud> c = LoadPcdFile(testing::ModelNetPath(rel));
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  StatusOr<PreparedObject> o = PrepareObject(testing::Transform(*c, r, t, s), ValidationLimits{});
  EXPECT_TRUE(o.ok()) << o.status().ToString();
  return std::move(o).value();
}

TEST(CnnEncoder, LoadsTheSharedModelWithItsPublishedHash) {
  auto enc = LoadOrDie(DefaultOptions());
  ASSERT_TRUE(enc);
  EXPECT_EQ(enc->dimension(), 3u * 1280);  // concatenated views by default
  // ../shared/models/README.md lists this sha256 for the file.
  EXPECT_EQ(enc->model_sha256(),
            "d524a3006d7f8d8b7cbbfae886dee112abb817bf1898442a08280d62499b9a2c");
  EXPECT_NE(enc->fingerprint().find("sha256:d524a3006d7f8d8b"), std::string::npos);
}

TEST(CnnEncoder, RejectsAMissingModelAndAWrongFeatureSize) {
  CnnOptions o = DefaultOptions();
  o.model_path = "/nonexistent/model.onnx";
  EXPECT_EQ(CnnEncoder::Load(o).status().code(), StatusCode::kNotFound);
  o = DefaultOptions();
  o.feature_dim = 1000;
  EXPECT_EQ(CnnEncoder::Load(o).status().code(), StatusCode::kInvalidArgument);
  for (float margin : {-0.1f, 0.45f}) {
    o = DefaultOptions();
    o.render.margin = margin;
    StatusOr<std::unique_ptr<CnnEncoder>> bad = CnnEncoder::Load(o);
    EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument) << margin;
    EXPECT_NE(bad.status().message().find("between 0 and 0.4"), std::string::npos);
  }
}

TEST(CnnEncoder, BatchOfThreeEqualsThreeSingleForwards) {
  auto enc = LoadOrDie(DefaultOptions());
  ASSERT_TRUE(enc);
  const std::array<cv::Mat, 3> views = enc->Render(Prepare("chair/test/chair_0890.pcd"));
  StatusOr<cv::Mat> batch = enc->Forward({views[0], views[1], views[2]}, "feature");
  ASSERT_TRUE(batch.ok());
  ASSERT_EQ(batch->rows, 3);
  ASSERT_EQ(batch->cols, 1280);
  for (int v = 0; v < 3; ++v) {
    StatusOr<cv::Mat> single = enc->Forward({views[static_cast<std::size_t>(v)]}, "feature");
    ASSERT_TRUE(single.ok());
    EXPECT_LT(cv::norm(batch->row(v), single->row(0), cv::NORM_INF), 1e-4) << "view " << v;
  }
  // The three views see different things.
  EXPECT_GT(cv::norm(batch->row(0), batch->row(1), cv::NORM_L2), 1.0);
}

TEST(CnnEncoder, ASpatialMapOutputIsPooledAsConfigured) {
  // The last 1x1 conv's map (1280 x 5 x 5 at 150 px) is what the model's "feature" averages.
  const std::string map = "onnx_node!Conv_95_relu6";
  auto reference = LoadOrDie(DefaultOptions());
  ASSERT_TRUE(reference);
  const std::array<cv::Mat, 3> views = reference->Render(Prepare("chair/test/chair_0890.pcd"));
  const std::vector<cv::Mat> images(views.begin(), views.end());
  StatusOr<cv::Mat> feature = reference->Forward(images, "feature");
  ASSERT_TRUE(feature.ok());
  std::map<MapPooling, cv::Mat> pooled;
  for (MapPooling p : {MapPooling::kAvg, MapPooling::kMax, MapPooling::kGem, MapPooling::kNone}) {
    CnnOptions o = DefaultOptions();
    o.feature_output = map;
    o.map_pooling = p;
    o.feature_dim = p == MapPooling::kNone ? 1280 * 25 : 1280;
    auto enc = LoadOrDie(o);
    ASSERT_TRUE(enc);
    StatusOr<cv::Mat> f = enc->Forward(images, map);
    ASSERT_TRUE(f.ok()) << f.status().ToString();
    ASSERT_EQ(f->rows, 3);
    ASSERT_EQ(static_cast<std::size_t>(f->cols), o.feature_dim);
    pooled[p] = *f;
  }
  EXPECT_LT(cv::norm(pooled[MapPooling::kAvg], *feature, cv::NORM_INF), 1e-4);
  // Per channel: avg <= generalised mean (p = 3) <= max, and not all equal.
  cv::Mat below = pooled[MapPooling::kAvg] > pooled[MapPooling::kGem] + 1e-5f;
  cv::Mat above = pooled[MapPooling::kGem] > pooled[MapPooling::kMax] + 1e-5f;
  EXPECT_EQ(cv::countNonZero(below), 0);
  EXPECT_EQ(cv::countNonZero(above), 0);
  EXPECT_GT(cv::norm(pooled[MapPooling::kMax], pooled[MapPooling::kAvg], cv::NORM_INF), 0.1);
  // Unpooled: channel-major 5 x 5 positions; their mean is the feature again.
  const cv::Mat flat = pooled[MapPooling::kNone];
  for (int c : {0, 639, 1279}) {
    for (int v = 0; v < 3; ++v) {
      const float* pos = flat.ptr<float>(v) + c * 25;
      const float mean = std::accumulate(pos, pos + 25, 0.0f) / 25;
      EXPECT_NEAR(mean, feature->at<float>(v, c), 1e-4) << "view " << v << " channel " << c;
    }
  }
}

// Largest |a - b| over the largest |b|: batched and single forwards differ only by float
// rounding in the convolutions.
double RelativeDifference(const Descriptor& a, const Descriptor& b) {
  double diff = 0, scale = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    diff = std::max(diff, static_cast<double>(std::abs(a[i] - b[i])));
    scale = std::max(scale, static_cast<double>(std::abs(b[i])));
  }
  return diff / scale;
}

// The networks per batch size are OpenCV DNN's (the default engine, named here as it matters).
CnnOptions OpenCvOptions() {
  CnnOptions o = DefaultOptions();
  o.engine = CnnEngine::kOpenCv;
  return o;
}

TEST(CnnEncoder, ABatchOfSevenRunsInChunksAndGivesEveryObjectItsOwnDescriptor) {
  auto enc = LoadOrDie(OpenCvOptions());
  ASSERT_TRUE(enc);
  EXPECT_EQ(enc->NetworkBatchSizes(), (std::vector<std::size_t>{3}));  // Load's own forward
  std::vector<PreparedObject> objects;
  for (const char* rel :
       {"chair/test/chair_0890.pcd", "table/test/table_0393.pcd", "monitor/test/monitor_0466.pcd",
        "toilet/test/toilet_0345.pcd", "sofa/test/sofa_0681.pcd", "bed/train/bed_0001.pcd",
        "chair/train/chair_0001.pcd"}) {
    objects.push_back(Prepare(rel));
  }
  std::vector<const PreparedObject*> batch;
  std::vector<std::unique_ptr<StagedObject>> staged;
  std::vector<const StagedObject*> staged_batch;
  for (const PreparedObject& o : objects) {
    batch.push_back(&o);
    staged.push_back(enc->Stage(o).value());
    staged_batch.push_back(staged.back().get());
  }
  // 7 objects run as forwards of 4, 2 and 1 (12, 6 and 3 images): each answer must still be in
  // its object's place, whether the views were rendered by EncodeBatch or staged beforehand.
  StatusOr<std::vector<Descriptor>> together = enc->EncodeBatch(batch);
  StatusOr<std::vector<Descriptor>> from_staged = enc->EncodeStaged(staged_batch);
  ASSERT_TRUE(together.ok() && from_staged.ok());
  // The chunks' networks, and no 21-image one.
  EXPECT_EQ(enc->NetworkBatchSizes(), (std::vector<std::size_t>{3, 6, 12}));
  ASSERT_EQ(together->size(), objects.size());
  ASSERT_EQ(from_staged->size(), objects.size());
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const Descriptor alone = enc->Encode(objects[i]).value();
    EXPECT_LT(RelativeDifference((*together)[i], alone), 1e-3) << "object " << i;
    EXPECT_LT(RelativeDifference((*from_staged)[i], alone), 1e-3) << "object " << i;
  }
  // Neighbours in the batch are different objects, so a shifted answer would show.
  EXPECT_GT(RelativeDifference((*together)[0], (*together)[1]), 0.05);
}

TEST(CnnEncoder, WarmUpPlansTheNetworkOfEveryChunkSize) {
  auto enc = LoadOrDie(OpenCvOptions());
  ASSERT_TRUE(enc);
  ASSERT_TRUE(enc->WarmUp(5, {}).ok());  // chunks of 1, 2 and 4 objects
  EXPECT_EQ(enc->NetworkBatchSizes(), (std::vector<std::size_t>{3, 6, 12}));
  ASSERT_TRUE(enc->WarmUp(64, {}).ok());  // never chunks above 8 objects
  EXPECT_EQ(enc->NetworkBatchSizes(), (std::vector<std::size_t>{3, 6, 12, 24}));
}

// A stop asked for before the warm-up plans nothing more: the daemon that is stopping does not
// wait for networks nobody will use.
TEST(CnnEncoder, AWarmUpAskedToStopPlansNoFurtherNetwork) {
  auto enc = LoadOrDie(OpenCvOptions());
  ASSERT_TRUE(enc);
  std::stop_source stop;
  stop.request_stop();
  const Status s = enc->WarmUp(8, stop.get_token());
  EXPECT_EQ(s.code(), StatusCode::kCancelled) << s.message();
  EXPECT_EQ(enc->NetworkBatchSizes(), (std::vector<std::size_t>{3}));  // Load's own
  EXPECT_TRUE(enc->WarmUp(2, {}).ok());
  EXPECT_EQ(enc->NetworkBatchSizes(), (std::vector<std::size_t>{3, 6}));
}

// The build tree has the libtorch module, so auto runs libtorch float32: the same descriptors
// as OpenCV DNN's (to float rounding) under the same fingerprint, whether one object or a batch.
TEST(CnnEncoder, TheTorchEngineGivesOpenCvsDescriptorsUnderItsFingerprint) {
  auto opencv = LoadOrDie(OpenCvOptions());
  CnnOptions auto_options = DefaultOptions();
  auto_options.engine = CnnEngine::kAuto;
  auto automatic = LoadOrDie(auto_options);
  CnnOptions torch_options = DefaultOptions();
  torch_options.engine = CnnEngine::kTorch;
  auto torch = LoadOrDie(torch_options);
  ASSERT_TRUE(opencv && automatic && torch);
  EXPECT_EQ(opencv->engine(), CnnEngine::kOpenCv);
  EXPECT_EQ(automatic->engine(), CnnEngine::kTorch);
  EXPECT_EQ(automatic->engine_fallback(), "");
  EXPECT_EQ(torch->network_engine(), "torch");
  EXPECT_LT(torch->engine_difference(), 1e-4);
  EXPECT_EQ(torch->fingerprint(), opencv->fingerprint());
  std::vector<PreparedObject> objects;
  for (const char* rel : {"chair/test/chair_0890.pcd", "table/test/table_0393.pcd",
                          "monitor/test/monitor_0466.pcd"}) {
    objects.push_back(Prepare(rel));
  }
  std::vector<const PreparedObject*> batch;
  for (const PreparedObject& o : objects) batch.push_back(&o);
  StatusOr<std::vector<Descriptor>> by_torch = torch->EncodeBatch(batch);
  ASSERT_TRUE(by_torch.ok()) << by_torch.status().ToString();
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const Descriptor reference = opencv->Encode(objects[i]).value();
    EXPECT_LT(RelativeDifference((*by_torch)[i], reference), 1e-4) << "object " << i;
    EXPECT_LT(RelativeDifference(torch->Encode(objects[i]).value(), reference), 1e-4);
  }
  EXPECT_GT(RelativeDifference((*by_torch)[0], (*by_torch)[1]), 0.05);
}

// bfloat16 keeps 8 bits of mantissa: its descriptors are near OpenCV's but not the same numbers,
// so its memories carry their own fingerprint.
TEST(CnnEncoder, TheBFloat16EngineIsNearButHasItsOwnFingerprint) {
  auto opencv = LoadOrDie(OpenCvOptions());
  CnnOptions o = DefaultOptions();
  o.engine = CnnEngine::kTorchBf16;
  auto bf16 = LoadOrDie(o);
  ASSERT_TRUE(opencv && bf16);
  EXPECT_EQ(bf16->fingerprint(), opencv->fingerprint() + "/engine=torch-bf16");
  const PreparedObject chair = Prepare("chair/test/chair_0890.pcd");
  const PreparedObject table = Prepare("table/test/table_0393.pcd");
  const Descriptor reference = opencv->Encode(chair).value();
  const Descriptor near = bf16->Encode(chair).value();
  const Descriptor other = opencv->Encode(table).value();
  EXPECT_GT(RelativeDifference(near, reference), 0.0);
  // Closer to the same chair through OpenCV than that chair is to a table.
  const auto chi2 = [](const Descriptor& a, const Descriptor& b) {
    return ChiSquaredDistance(a.data(), b.data(), a.size());
  };
  EXPECT_LT(chi2(near, reference), 0.2f * chi2(reference, other));
}

// An output the libtorch engine does not compute (it averages the last convolution's map; here
// the map's maximum is asked for) is refused when asked for by name, and auto runs OpenCV.
TEST(CnnEncoder, AnOutputTheTorchEngineCannotComputeIsRefusedOrRunByOpenCv) {
  CnnOptions o = DefaultOptions();
  o.feature_output = "onnx_node!Conv_95_relu6";
  o.map_pooling = MapPooling::kMax;
  o.engine = CnnEngine::kOpenCv;
  StatusOr<std::unique_ptr<CnnEncoder>> opencv = CnnEncoder::Load(o);
  ASSERT_TRUE(opencv.ok()) << opencv.status().ToString();
  o.engine = CnnEngine::kTorch;
  StatusOr<std::unique_ptr<CnnEncoder>> torch = CnnEncoder::Load(o);
  ASSERT_FALSE(torch.ok());
  EXPECT_EQ(torch.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(torch.status().message(), ::testing::HasSubstr("cnn_engine torch: "));
  EXPECT_THAT(torch.status().message(), ::testing::HasSubstr("cnn_engine opencv runs any model"));
  o.engine = CnnEngine::kAuto;
  StatusOr<std::unique_ptr<CnnEncoder>> automatic = CnnEncoder::Load(o);
  ASSERT_TRUE(automatic.ok()) << automatic.status().ToString();
  EXPECT_EQ((*automatic)->engine(), CnnEngine::kOpenCv);
  EXPECT_NE((*automatic)->engine_fallback(), "");
  EXPECT_EQ((*automatic)->fingerprint(), (*opencv)->fingerprint());
}

TEST(CnnEncoder, EngineNamesReadBackAndAWrongOneSaysTheChoices) {
  for (CnnEngine e :
       {CnnEngine::kAuto, CnnEngine::kOpenCv, CnnEngine::kTorch, CnnEngine::kTorchBf16}) {
    EXPECT_EQ(ParseCnnEngine(CnnEngineName(e)).value(), e);
  }
  const StatusOr<CnnEngine> bad = ParseCnnEngine("tpu");
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(bad.status().message(), ::testing::HasSubstr("auto, opencv, torch or torch-bf16"));
}

TEST(CnnEncoder, RefusesAnObjectStagedByAnotherEncoder) {
  auto enc = LoadOrDie(DefaultOptions());
  ASSERT_TRUE(enc);
  const PreparedObject chair = Prepare("chair/test/chair_0890.pcd");
  // Another CNN encoder may render differently (here: depth images).
  CnnOptions depth = DefaultOptions();
  depth.render.kind = ImageKind::kDepth;
  auto other = LoadOrDie(depth);
  ASSERT_TRUE(other);
  std::unique_ptr<StagedObject> by_other = other->Stage(chair).value();
  const StagedObject* theirs[] = {by_other.get()};
  EXPECT_EQ(enc->EncodeStaged(theirs).status().code(), StatusCode::kInternal);
  const GoodEncoder good{GoodOptions{}};
  std::unique_ptr<StagedObject> foreign = good.Stage(chair).value();
  const StagedObject* one[] = {foreign.get()};
  EXPECT_EQ(enc->EncodeStaged(one).status().code(), StatusCode::kInternal);
  // The other way round too: GOOD's default EncodeStaged knows only its own.
  std::unique_ptr<StagedObject> rendered = enc->Stage(chair).value();
  const StagedObject* mine[] = {rendered.get()};
  EXPECT_EQ(good.EncodeStaged(mine).status().code(), StatusCode::kInternal);
  // And its own staged object gives its Encode.
  const StagedObject* own[] = {foreign.get()};
  EXPECT_EQ(good.EncodeStaged(own).value().front(), good.Encode(chair).value());
}

int Top1(const CnnEncoder& enc, const std::string& image) {
  std::ifstream file(testing::SharedPath("models/testdata/" + image), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  StatusOr<cv::Mat> decoded = DecodePng(bytes);
  EXPECT_TRUE(decoded.ok()) << image << ": " << decoded.status().message();
  const cv::Mat img = decoded.ok() ? *decoded : cv::Mat();
  StatusOr<cv::Mat> logits = enc.Forward({img}, "output");
  EXPECT_TRUE(logits.ok());
  cv::Point best;
  cv::minMaxLoc(*logits, nullptr, nullptr, nullptr, &best);
  return best.x;
}

TEST(CnnEncoder, ClassifiesKnownImagesAsTheirImageNetClass) {
  // Whole image resized to 224 x 224, ImageNet mean/std in RGB (shared/models/README.md).
  auto enc = LoadOrDie(DefaultOptions(224));
  ASSERT_TRUE(enc);
  EXPECT_EQ(Top1(*enc, "coffee.png"), 967);   // espresso
  EXPECT_EQ(Top1(*enc, "chelsea.png"), 285);  // Egyptian cat
}

TEST(CnnEncoder, DescriptorIsPooledFromTheThreeViews) {
  CnnOptions o = DefaultOptions();
  o.pooling = Pooling::kMax;
  auto max_enc = LoadOrDie(o);
  o.pooling = Pooling::kConcat;
  auto concat_enc = LoadOrDie(o);
  ASSERT_TRUE(max_enc && concat_enc);
  const PreparedObject chair = Prepare("chair/test/chair_0890.pcd");
  StatusOr<Descriptor> m = max_enc->Encode(chair), c = concat_enc->Encode(chair);
  ASSERT_TRUE(m.ok() && c.ok());
  ASSERT_EQ(m->size(), 1280u);
  ASSERT_EQ(c->size(), 3840u);
  for (std::size_t i = 0; i < 1280; ++i) {
    EXPECT_FLOAT_EQ((*m)[i], std::max({(*c)[i], (*c)[1280 + i], (*c)[2560 + i]}));
  }
}

TEST(CnnEncoder, TransformedObjectStaysFarCloserToItselfThanToOthers) {
  auto enc = LoadOrDie(DefaultOptions());
  ASSERT_TRUE(enc);
  const char* objects[] = {"chair/test/chair_0890.pcd", "table/test/table_0393.pcd",
                           "monitor/test/monitor_0466.pcd", "toilet/test/toilet_0345.pcd",
                           "sofa/test/sofa_0681.pcd"};
  std::vector<Descriptor> base;
  for (const char* o : objects) base.push_back(*enc->Encode(Prepare(o)));
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> scale(0.2, 5.0), shift(-100, 100);
  for (std::size_t i = 0; i < base.size(); ++i) {
    float nearest_other = 1e30f;
    for (std::size_t j = 0; j < base.size(); ++j) {
      if (j != i) {
        nearest_other = std::min(
            nearest_other, ChiSquaredDistance(base[i].data(), base[j].data(), base[i].size()));
      }
    }
    for (int trial = 0; trial < 3; ++trial) {
      const PreparedObject moved =
          Prepare(objects[i], testing::RandomRotation(rng),
                  Eigen::Vector3d(shift(rng), shift(rng), shift(rng)), scale(rng));
      StatusOr<Descriptor> d = enc->Encode(moved);
      ASSERT_TRUE(d.ok());
      const float self = ChiSquaredDistance(base[i].data(), d->data(), d->size());
      EXPECT_LT(self, 0.1f * nearest_other) << objects[i] << " trial " << trial;
    }
  }
}

}  // namespace
}  // namespace orthonet
