// Whole frames through the real orthonetd and the real C++ client: real mOSD Kinect scenes in,
// every object on the table out (category, pose, box, points, view_id); teaching and correcting
// a scene's object by its view_id, kept across a SIGKILL; a depth image of a table; boxes and
// cylinders of other scenes recognized with the real CNN, all objects of a scene in one batch;
// scenes with no plane, only NaNs or too many points get an actionable status and change nothing.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <set>

#include "daemon_fixture.h"
#include "labelled_scene.h"
#include "orthonet/client/client.h"
#include "shared_data.h"

namespace orthonet {
namespace {

using ::testing::HasSubstr;

std::string Mosd(int n) {
  return testing::SharedPath("datasets/mosd/learn/learn" + std::to_string(n) + ".pcd");
}

v1::PointCloud PcdFile(const std::string& path) {
  v1::PointCloud cloud;
  std::string error;
  EXPECT_TRUE(CloudFromPcdFile(path, &cloud, &error)) << error;
  return cloud;
}

std::size_t TrueObjects(int n) {
  StatusOr<LabelledScene> s = LoadMosdScene(Mosd(n), n);
  EXPECT_TRUE(s.ok());
  return s.ok() ? GroundTruthObjects(*s).size() : 0;
}

class SceneTest : public testing::DaemonFixture {
 protected:
  SceneTest() : DaemonFixture("orthonet_scene") {}
  // Whole frames take longer than single objects under the sanitizers.
  void Start(const std::vector<std::string>& flags = {}) {
    DaemonFixture::Start(flags, ClientOptions{.timeout = std::chrono::seconds(60)});
  }
};

TEST_F(SceneTest, ARealSceneGivesEachObjectOnTheTable) {
  Start();
  v1::SceneOptions options;
  options.set_return_indices(true);
  const auto r = client_->RecognizeScene(PcdFile(Mosd(0)), options);
  ASSERT_TRUE(r.ok()) << r.status.error_message();
  const v1::RecognizeSceneResponse& s = r.response;
  EXPECT_TRUE(s.organized());
  EXPECT_EQ(s.scene_points(), 640u * 480u);
  EXPECT_GT(s.plane_inliers(), 1000u);
  // The camera looks down at the table: its normal points back towards the camera (-z mostly).
  EXPECT_LT(s.plane().c(), -0.5f);
  EXPECT_GT(s.plane().d(), 0.0f);
  ASSERT_EQ(static_cast<std::size_t>(s.objects_size()), TrueObjects(0));
  std::set<std::string> ids;
  for (const v1::SceneObject& o : s.objects()) {
    EXPECT_EQ(static_cast<std::uint32_t>(o.indices_size()), o.points());
    EXPECT_FALSE(o.recognition().known());  // nothing is taught yet
    EXPECT_GT(o.recognition().pose().size().x(), 0.02);
    EXPECT_LT(o.recognition().pose().size().x(), 0.6);
    ids.insert(o.recognition().view_id());
    // Indices are pixels of the 640 x 480 frame.
    for (std::uint32_t i : o.indices()) ASSERT_LT(i, 640u * 480u);
  }
  EXPECT_EQ(ids.size(), static_cast<std::size_t>(s.objects_size()));
  EXPECT_GT(s.timings().plane_ms(), 0.0);
  EXPECT_GT(s.timings().encode_ms(), 0.0);
  // Without return_indices the answer carries no indices.
  const auto lean = client_->RecognizeScene(PcdFile(Mosd(0)));
  ASSERT_TRUE(lean.ok());
  EXPECT_EQ(lean.response.objects(0).indices_size(), 0);
  EXPECT_EQ(lean.response.objects(0).points(), s.objects(0).points());
}

TEST_F(SceneTest, ASceneObjectIsTaughtAndCorrectedByItsViewIdAndSurvivesAKill) {
  Start();
  const auto first = client_->RecognizeScene(PcdFile(Mosd(0)));
  ASSERT_TRUE(first.ok()) << first.status.error_message();
  ASSERT_GE(first.response.objects_size(), 2);
  const auto taught =
      client_->TeachViews("box", {first.response.objects(0).recognition().view_id()}, "scene-1");
  ASSERT_TRUE(taught.ok()) << taught.status.error_message();
  EXPECT_EQ(taught.response.stored_views(), 1u);
  EXPECT_TRUE(taught.response.created());
  // The same request id again stores nothing.
  const auto again =
      client_->TeachViews("box", {first.response.objects(0).recognition().view_id()}, "scene-1");
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again.response.category_views(), 1u);
  // "The second object is a box too."
  const auto corrected =
      client_->CorrectView(first.response.objects(1).recognition().view_id(), "box");
  ASSERT_TRUE(corrected.ok()) << corrected.status.error_message();
  EXPECT_EQ(corrected.response.category_views(), 2u);
  // An expired or made-up view id stores nothing.
  const auto unknown = client_->TeachViews("box", {"no-such-view"});
  EXPECT_EQ(unknown.status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(unknown.status.error_message(), HasSubstr("no-such-view"));

  // The same scene again: its objects are boxes now.
  const auto second = client_->RecognizeScene(PcdFile(Mosd(0)));
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(second.response.objects(0).recognition().category(), "box");

  daemon_->Kill();
  Start();
  const auto info = client_->GetCategory("box");
  ASSERT_TRUE(info.ok()) << info.status.error_message();
  EXPECT_EQ(info.response.category().views(), 2u);
  EXPECT_EQ(info.response.views(0).points(), first.response.objects(0).points());
}

// A table 1 m below a camera looking straight down, with two boxes on it, as a 16-bit depth
// image (millimetres) of 320 x 240 pixels.
v1::PointCloud TableDepthImage() {
  constexpr int w = 320, h = 240;
  constexpr double f = 300, cx = 159.5, cy = 119.5;
  std::vector<std::uint16_t> mm(w * h, 0);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const double rx = (u - cx) / f, ry = (v - cy) / f;
      if (std::abs(rx) > 0.45 || std::abs(ry) > 0.35) continue;  // beyond the table: no depth
      double z = 1.0;
      const double top1 = 0.88, top2 = 0.92;  // box tops 12 and 8 cm above the table
      if (rx * top1 > -0.25 && rx * top1 < -0.1 && ry * top1 > -0.1 && ry * top1 < 0.05) z = top1;
      if (rx * top2 > 0.05 && rx * top2 < 0.2 && ry * top2 > 0.0 && ry * top2 < 0.12) z = top2;
      mm[static_cast<std::size_t>(v) * w + u] = static_cast<std::uint16_t>(std::lround(z * 1000));
    }
  }
  v1::PointCloud c;
  v1::DepthImage* d = c.mutable_depth();
  d->set_width(w);
  d->set_height(h);
  d->set_encoding("16UC1");
  d->set_data(std::string(reinterpret_cast<const char*>(mm.data()), mm.size() * 2));
  d->set_fx(f);
  d->set_fy(f);
  d->set_cx(cx);
  d->set_cy(cy);
  c.set_frame_id("camera_depth_optical_frame");
  return c;
}

TEST_F(SceneTest, ADepthImageSceneKeepsItsPixels) {
  Start();
  v1::SceneOptions options;
  options.set_return_indices(true);
  const auto r = client_->RecognizeScene(TableDepthImage(), options);
  ASSERT_TRUE(r.ok()) << r.status.error_message();
  EXPECT_TRUE(r.response.organized());
  EXPECT_EQ(r.response.scene_points(), 320u * 240u);
  ASSERT_EQ(r.response.objects_size(), 2);
  // The larger box (the first) lies left of the image's centre; its pixels say so.
  for (std::uint32_t i : r.response.objects(0).indices()) ASSERT_LT(i % 320, 160u);
  EXPECT_EQ(r.response.objects(0).recognition().pose().frame_id(), "camera_depth_optical_frame");
  EXPECT_NEAR(r.response.plane().d(), 1.0, 0.01);
  // A region of interest over the right half finds the smaller box alone.
  v1::SceneOptions right;
  right.mutable_roi_min()->set_x(0.0);
  right.mutable_roi_min()->set_y(-1.0);
  right.mutable_roi_min()->set_z(0.0);
  right.mutable_roi_max()->set_x(1.0);
  right.mutable_roi_max()->set_y(1.0);
  right.mutable_roi_max()->set_z(2.0);
  const auto half = client_->RecognizeScene(TableDepthImage(), right);
  ASSERT_TRUE(half.ok()) << half.status.error_message();
  ASSERT_EQ(half.response.objects_size(), 1);
  EXPECT_GT(half.response.objects(0).recognition().pose().position().x(), 0.0);
}

TEST_F(SceneTest, BoxesAndCylindersOfOtherScenesAreRecognizedByTheCnnInOneBatchPerScene) {
  Start({"--encoder", "cnn", "--cnn-model",
         testing::SharedPath("models/mobilenetv2-12-int8-dequant-f32.onnx")});
  // Teach every object of two box scenes and two cylinder scenes.
  for (const auto& [scene, category] : std::vector<std::pair<int, std::string>>{
           {0, "box"}, {2, "box"}, {33, "cylinder"}, {35, "cylinder"}}) {
    const auto r = client_->RecognizeScene(PcdFile(Mosd(scene)));
    ASSERT_TRUE(r.ok()) << r.status.error_message();
    std::vector<std::string> ids;
    for (const auto& o : r.response.objects()) ids.push_back(o.recognition().view_id());
    ASSERT_FALSE(ids.empty());
    ASSERT_TRUE(client_->TeachViews(category, ids).ok());
  }
  // Scenes never taught.
  std::size_t asked = 0, right = 0;
  for (const auto& [scene, category] : std::vector<std::pair<int, std::string>>{
           {5, "box"}, {9, "box"}, {38, "cylinder"}, {41, "cylinder"}}) {
    const auto before = client_->GetStats();
    const auto r = client_->RecognizeScene(PcdFile(Mosd(scene)));
    ASSERT_TRUE(r.ok()) << r.status.error_message();
    const auto after = client_->GetStats();
    // One encoder batch for all of the scene's objects.
    EXPECT_EQ(after.response.encoder_queue().batches() - before.response.encoder_queue().batches(),
              1u);
    EXPECT_EQ(after.response.encoder_queue().objects() - before.response.encoder_queue().objects(),
              static_cast<std::uint64_t>(r.response.objects_size()));
    for (const auto& o : r.response.objects()) {
      ++asked;
      right += o.recognition().category() == category;
    }
  }
  ASSERT_GE(asked, 8u);
  // Measured: docs/results/scenes.md. A floor well below it, so a regression fails.
  EXPECT_GE(static_cast<double>(right) / static_cast<double>(asked), 0.75)
      << right << " of " << asked;
}

TEST_F(SceneTest, BadScenesGetActionableStatusesAndChangeNothing) {
  Start({"--scene-max-points", "400000"});
  ASSERT_TRUE(client_->TeachViews("box", {}).status.error_code() ==
              grpc::StatusCode::INVALID_ARGUMENT);
  const auto first = client_->RecognizeScene(PcdFile(Mosd(0)));
  ASSERT_TRUE(first.ok());
  ASSERT_TRUE(client_->TeachViews("box", {first.response.objects(0).recognition().view_id()}).ok());

  // Only NaNs: an organized frame whose pixels all lack depth.
  v1::PointCloud nans;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < 300; ++i) nans.add_xyz(nan);
  auto r = client_->RecognizeScene(nans);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(r.status.error_message(), HasSubstr("finite points"));
  // No plane: points scattered through a cube (a 2 cm slab holds about 100 of them).
  v1::PointCloud cube;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int i = 0; i < 5000; ++i) {
    cube.add_xyz(u(rng));
    cube.add_xyz(u(rng));
    cube.add_xyz(1.0f + u(rng));
  }
  r = client_->RecognizeScene(cube);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(r.status.error_message(), HasSubstr("no support plane"));
  // Too many points for this daemon.
  v1::PointCloud big;
  for (int i = 0; i < 3 * 400001; ++i) big.add_xyz(static_cast<float>(i % 1000) * 0.001f);
  r = client_->RecognizeScene(big);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(r.status.error_message(), HasSubstr("scene_max_points"));
  // Options that cannot hold.
  v1::SceneOptions half_roi;
  half_roi.mutable_roi_min()->set_x(0);
  r = client_->RecognizeScene(PcdFile(Mosd(0)), half_roi);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(r.status.error_message(), HasSubstr("roi_min and roi_max"));
  v1::SceneOptions too_many;
  too_many.set_max_objects(1000);
  r = client_->RecognizeScene(PcdFile(Mosd(0)), too_many);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  // An empty table is an answer, with its reason.
  v1::SceneOptions tall;
  tall.set_min_object_size(5.0f);
  tall.set_max_object_size(6.0f);
  r = client_->RecognizeScene(PcdFile(Mosd(0)), tall);
  ASSERT_TRUE(r.ok()) << r.status.error_message();
  EXPECT_EQ(r.response.objects_size(), 0);
  EXPECT_THAT(r.response.diagnosis(), HasSubstr("too small"));

  // Still serving, the memory as it was.
  const auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.views(), 1u);
  EXPECT_EQ(info.response.scene_max_points(), 400000u);
  EXPECT_TRUE(client_->RecognizeScene(PcdFile(Mosd(0))).ok());
}

}  // namespace
}  // namespace orthonet
