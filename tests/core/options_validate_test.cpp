// Every options struct of core checks its own ranges (Validate), with a message naming the
// setting as orthonetd calls it: the defaults pass, one bad field of each is refused, and the
// functions that take the options refuse them too. (ClassifierOptions, in orthonet_classifier:
// tests/core/classifier/descriptor_classifier_test.cpp.)
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

#include "orthonet/core/encoders/batching_encoder.h"
#include "orthonet/core/encoders/encoder_factory.h"
#include "orthonet/core/geometry/prepared_object.h"
#include "orthonet/core/geometry/validation.h"
#include "orthonet/core/memory/cluster_index.h"
#include "orthonet/core/memory/instance_memory.h"
#include "orthonet/core/memory/open_set.h"
#include "orthonet/core/scenes/scene_segmentation.h"

namespace orthonet {
namespace {

using ::testing::HasSubstr;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// `bad` refused with a message holding `says`; the defaults (`good`) accepted.
template <typename Options>
void ExpectRefused(const Options& good, const Options& bad, const std::string& says) {
  EXPECT_TRUE(good.Validate().ok()) << good.Validate().ToString();
  const Status s = bad.Validate();
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << says;
  EXPECT_THAT(s.message(), HasSubstr(says));
}

TEST(OptionsValidate, EachStructRefusesOneBadField) {
  ValidationLimits limits;
  ValidationLimits few = limits;
  few.min_points = 2;
  ExpectRefused(limits, few, "min_points");
  ValidationLimits crossed = limits;
  crossed.min_points = 100, crossed.max_points = 10;
  ExpectRefused(limits, crossed, "max_points");

  CleanupOptions cleanup = SensorCleanupDefaults();
  CleanupOptions keep = cleanup;
  keep.cluster_keep_fraction = 1.5;
  ExpectRefused(cleanup, keep, "cleanup_cluster_keep_fraction");
  CleanupOptions stddev = cleanup;
  stddev.outlier_stddev = 0;
  ExpectRefused(cleanup, stddev, "cleanup_outlier_stddev");

  FrameOptions frame;
  FrameOptions zero_up = frame;
  zero_up.up = Eigen::Vector3d::Zero();
  ExpectRefused(frame, zero_up, "frame_up");
  FrameOptions nan_up = frame;
  nan_up.up = Eigen::Vector3d(0, std::nan(""), 1);
  ExpectRefused(frame, nan_up, "frame_up");

  RenderOptions render;
  RenderOptions tiny = render;
  tiny.resolution = 4;
  ExpectRefused(render, tiny, "cnn_input");
  RenderOptions splat = render;
  splat.splat_radius = kNaN;
  ExpectRefused(render, splat, "cnn_splat");

  GoodOptions good;
  GoodOptions bins = good;
  bins.bins = 65;
  ExpectRefused(good, bins, "good_bins");

  VfhOptions vfh;
  VfhOptions radius = vfh;
  radius.normal_radius = -1;
  ExpectRefused(vfh, radius, "normal radius");

  CnnOptions cnn;
  CnnOptions dim = cnn;
  dim.feature_dim = 0;
  ExpectRefused(cnn, dim, "cnn_feature_dim");
  CnnOptions std_dev = cnn;
  std_dev.std[1] = 0;
  ExpectRefused(cnn, std_dev, "deviations");

  EncoderSettings settings;
  EncoderSettings unknown = settings;
  unknown.kind = "sift";
  ExpectRefused(settings, unknown, "unknown encoder 'sift'");
  EncoderSettings bad_cnn = settings;
  bad_cnn.kind = "cnn";
  bad_cnn.cnn.render.resolution = 2000;
  EXPECT_THAT(bad_cnn.Validate().message(), HasSubstr("cnn_input"));

  BatchingOptions batching;
  BatchingOptions none = batching;
  none.max_batch_objects = 0;
  ExpectRefused(batching, none, "cnn_batch_objects");

  ClusterIndexOptions index;
  ClusterIndexOptions lists = index;
  lists.lists = 0;
  ExpectRefused(index, lists, "list");

  SearchOptions search;
  SearchOptions probe = search;
  probe.index_probe = 0;
  ExpectRefused(search, probe, "index_probe");

  OpenSetOptions open_set;
  OpenSetOptions quantile = open_set;
  quantile.quantile = 1.5;
  ExpectRefused(open_set, quantile, "unknown_quantile");

  SceneOptions scene;
  SceneOptions heights = scene;
  heights.min_height = 0.6f;
  ExpectRefused(scene, heights, "scene_min_height");
}

TEST(OptionsValidate, TheFunctionsThatTakeOptionsRefuseBadOnes) {
  PointCloud cloud;
  for (int i = 0; i < 50; ++i)
    cloud.points.emplace_back(0.01f * i, 0.02f * (i % 7), 0.03f * (i % 5));
  ASSERT_TRUE(PrepareObject(cloud, {}, {}, {}).ok());
  FrameOptions zero_up;
  zero_up.up = Eigen::Vector3d::Zero();
  EXPECT_THAT(PrepareObject(cloud, {}, {}, zero_up).status().message(), HasSubstr("frame_up"));
  CleanupOptions keep;
  keep.cluster_keep_fraction = -0.1;
  EXPECT_THAT(PrepareObject(cloud, {}, keep, {}).status().message(),
              HasSubstr("cleanup_cluster_keep_fraction"));
  ValidationLimits crossed;
  crossed.min_points = 100, crossed.max_points = 10;
  EXPECT_THAT(ValidateCloud(cloud, crossed).message(), HasSubstr("max_points"));
  EncoderSettings good;
  good.good.bins = 0;
  EXPECT_THAT(MakeEncoder(good).status().message(), HasSubstr("good_bins"));
}

}  // namespace
}  // namespace orthonet
