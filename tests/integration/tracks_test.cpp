// Tracks through the real orthonetd and the real C++ client: views of one object sent with a
// track_id answer together, a Teach by track stores its key views on disk, and a SIGKILL and a
// restart forget the tracks (saying so) but not what they taught; a track past its TTL; a real
// mOSD frame seen by a moving camera keeps each object's track_id when the camera's pose is sent;
// bad poses and ids get clear statuses and change nothing.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <thread>

#include "daemon_fixture.h"
#include "daemon_requests.h"
#include "labelled_scene.h"
#include "orthonet/client/client.h"
#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/geometry/visible_points.h"
#include "shared_data.h"

namespace orthonet {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

// What a camera sees of a ModelNet object from `count` viewpoints above it.
std::vector<v1::PointCloud> PartialViews(const std::string& relative, std::size_t count) {
  const PointCloud whole = LoadPcdFile(testing::ModelNetPath(relative)).value();
  std::vector<v1::PointCloud> views;
  for (const Eigen::Vector3d& eye : HemisphereViewpoints(whole, count)) {
    views.push_back(CloudToProto(VisiblePart(whole, eye)));
  }
  return views;
}

v1::PointCloud Whole(const std::string& relative) {
  v1::PointCloud cloud;
  std::string error;
  EXPECT_TRUE(CloudFromPcdFile(testing::ModelNetPath(relative), &cloud, &error)) << error;
  return cloud;
}

class TracksTest : public testing::DaemonFixture {
 protected:
  TracksTest() : DaemonFixture("orthonet_tracks") {}
  void StartSlow(const std::vector<std::string>& flags = {}) {
    Start(flags, ClientOptions{.timeout = std::chrono::seconds(60)});
  }
};

TEST_F(TracksTest, ATrackAnswersTogetherTeachesItsKeyViewsAndAKillForgetsOnlyTheTrack) {
  Start({"--unknown-distance", "0", "--track-key-views", "3"});
  ASSERT_TRUE(client_
                  ->Teach("chair", {Whole("chair/train/chair_0001.pcd"),
                                    Whole("chair/train/chair_0002.pcd")})
                  .ok());
  const std::vector<v1::PointCloud> sofa = PartialViews("sofa/train/sofa_0001.pcd", 5);
  for (std::size_t i = 0; i < sofa.size(); ++i) {
    const auto r = client_->RecognizeInTrack(sofa[i], "sofa-turning");
    ASSERT_TRUE(r.ok()) << r.status.error_message();
    EXPECT_EQ(r.response.track().track_id(), "sofa-turning");
    EXPECT_EQ(r.response.track().views(), i + 1);
    EXPECT_EQ(r.response.track().category(), "chair");  // all the memory knows
  }
  auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.tracks_held(), 1u);
  EXPECT_EQ(info.response.track_views_held(), 5u);
  EXPECT_GT(info.response.track_bytes_held(), 5u * 1000u);
  EXPECT_EQ(info.response.track_key_views(), 3u);

  const auto taught = client_->TeachTrack("sofa", "sofa-turning", "teach-sofa-1");
  ASSERT_TRUE(taught.ok()) << taught.status.error_message();
  EXPECT_EQ(taught.response.stored_views(), 3u);
  EXPECT_TRUE(taught.response.created());
  // The track now answers sofa: its views were scored again on the new memory.
  const auto again = client_->RecognizeInTrack(sofa[0], "sofa-turning");
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again.response.track().category(), "sofa");
  EXPECT_EQ(again.response.track().views(), 6u);

  // A SIGKILL right after the acknowledged Teach: the restarted daemon has forgotten the track
  // (and says what happened), and the taught views are on disk.
  client_.reset();
  daemon_->Kill();
  Start({"--unknown-distance", "0", "--track-key-views", "3"});
  const auto category = client_->GetCategory("sofa");
  ASSERT_TRUE(category.ok());
  EXPECT_EQ(category.response.views_size(), 3);
  // A track is one object: its key views are filed together for the calibrated unknown.
  EXPECT_EQ(category.response.category().objects(), 1u);
  EXPECT_THAT(category.response.views(0).object(), StartsWith("track sofa-turning "));
  EXPECT_EQ(category.response.views(2).object(), category.response.views(0).object());
  const auto gone = client_->TeachTrack("sofa", "sofa-turning");
  EXPECT_EQ(gone.status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(gone.status.error_message(), HasSubstr("unknown to this daemon"));
  EXPECT_THAT(gone.status.error_message(), HasSubstr("nothing was stored"));
  const auto restarted = client_->RecognizeInTrack(sofa[1], "sofa-turning");
  ASSERT_TRUE(restarted.ok());
  EXPECT_EQ(restarted.response.track().views(), 1u);
  EXPECT_EQ(client_->GetCategory("sofa").response.views_size(), 3);
}

TEST_F(TracksTest, ATrackPastItsTtlIsNotFoundSayingSoAndStartsAgain) {
  Start({"--track-ttl-seconds", "1"});
  ASSERT_TRUE(client_->Teach("chair", {Whole("chair/train/chair_0001.pcd")}).ok());
  ASSERT_TRUE(client_->RecognizeInTrack(Whole("chair/train/chair_0002.pcd"), "short").ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const auto late = client_->TeachTrack("chair", "short");
  EXPECT_EQ(late.status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(late.status.error_message(), HasSubstr("expired"));
  EXPECT_THAT(late.status.error_message(), HasSubstr("track_ttl_seconds (1 s)"));
  EXPECT_EQ(client_->GetCategory("chair").response.views_size(), 1);
  const auto again = client_->RecognizeInTrack(Whole("chair/train/chair_0002.pcd"), "short");
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again.response.track().restarted());
  EXPECT_EQ(again.response.track().views(), 1u);
  EXPECT_EQ(client_->GetMemoryInfo().response.tracks_expired(), 1u);
}

TEST_F(TracksTest, AMovingCamerasObjectsKeepTheirTrackIdsWhenItsPoseIsSent) {
  StartSlow();
  StatusOr<LabelledScene> scene =
      LoadMosdScene(testing::SharedPath("datasets/mosd/learn/learn14.pcd"), 14);
  ASSERT_TRUE(scene.ok());
  const std::size_t objects = GroundTruthObjects(*scene).size();
  std::vector<std::string> first;
  for (int k = 0; k < 3; ++k) {
    // The camera steps 8 cm sideways and turns 5 degrees per frame: the objects move more than
    // their box in its coordinates, not in the world's.
    const Eigen::Isometry3d world_from_camera =
        Eigen::Translation3d(0.08 * k, 0, 0) *
        Eigen::AngleAxisd(5.0 * k * M_PI / 180.0, Eigen::Vector3d::UnitY()) *
        Eigen::Isometry3d::Identity();
    v1::RecognizeSceneRequest req;
    *req.mutable_cloud() = MovedFrame(scene->cloud, world_from_camera.inverse());
    req.set_stream_id("kinect-1");
    // Without the pose the same frames look like objects that jumped: new ids (for those far
    // enough from the turn's axis to move more than half their box).
    v1::RecognizeSceneRequest blind = req;
    blind.set_stream_id("kinect-no-pose");
    SetTransform(world_from_camera, req.mutable_world_from_camera());
    const auto r = client_->RecognizeScene(req);
    const auto b = client_->RecognizeScene(blind);
    ASSERT_TRUE(b.ok()) << b.status.error_message();
    std::size_t fresh = 0;
    for (const auto& o : b.response.objects()) fresh += o.recognition().track().views() == 1;
    if (k > 0) EXPECT_GE(fresh, 2u) << "frame " << k;
    ASSERT_TRUE(r.ok()) << r.status.error_message();
    ASSERT_EQ(static_cast<std::size_t>(r.response.objects_size()), objects);
    std::vector<std::string> ids;
    for (const auto& o : r.response.objects()) {
      ids.push_back(o.track_id());
      EXPECT_EQ(o.recognition().track().track_id(), o.track_id());
      EXPECT_EQ(o.recognition().track().views(), static_cast<std::uint32_t>(k + 1));
    }
    std::sort(ids.begin(), ids.end());
    if (k == 0) {
      first = ids;
      EXPECT_THAT(ids.front(), HasSubstr("kinect-1/"));
    } else {
      EXPECT_EQ(ids, first) << "frame " << k;
    }
  }
  // A scene object's track is taught like any track.
  const auto taught = client_->TeachTrack("box", first.front());
  ASSERT_TRUE(taught.ok()) << taught.status.error_message();
  EXPECT_GE(taught.response.stored_views(), 1u);
}

TEST_F(TracksTest, BadPosesAndIdsGetClearStatusesAndChangeNothing) {
  Start();
  ASSERT_TRUE(client_->Teach("chair", {Whole("chair/train/chair_0001.pcd")}).ok());
  v1::PointCloud scene;
  std::string error;
  ASSERT_TRUE(
      CloudFromPcdFile(testing::SharedPath("datasets/mosd/learn/learn0.pcd"), &scene, &error));
  auto scene_with = [&](const std::string& stream, auto pose) {
    v1::RecognizeSceneRequest req;
    *req.mutable_cloud() = scene;
    req.set_stream_id(stream);
    pose(req.mutable_world_from_camera());
    return client_->RecognizeScene(req);
  };
  const auto nan = scene_with("cam", [](v1::Transform* t) {
    t->mutable_translation()->set_x(std::numeric_limits<double>::quiet_NaN());
    t->mutable_rotation()->set_w(1);
  });
  EXPECT_EQ(nan.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(nan.status.error_message(), HasSubstr("NaN"));
  const auto unset = scene_with("cam", [](v1::Transform* t) { t->mutable_translation(); });
  EXPECT_EQ(unset.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(unset.status.error_message(), HasSubstr("unit quaternion"));
  const auto scaled = scene_with("cam", [](v1::Transform* t) { t->mutable_rotation()->set_w(2); });
  EXPECT_EQ(scaled.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  const auto no_stream = scene_with("", [](v1::Transform* t) { t->mutable_rotation()->set_w(1); });
  EXPECT_EQ(no_stream.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(no_stream.status.error_message(), HasSubstr("stream_id"));
  const auto bad_stream =
      scene_with("a stream", [](v1::Transform* t) { t->mutable_rotation()->set_w(1); });
  EXPECT_EQ(bad_stream.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);

  const auto bad_track = client_->RecognizeInTrack(Whole("chair/train/chair_0002.pcd"), "a\nb");
  EXPECT_EQ(bad_track.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(bad_track.status.error_message(), HasSubstr("track_id"));
  const auto unknown = client_->CorrectTrack("never-seen", "table");
  EXPECT_EQ(unknown.status.error_code(), grpc::StatusCode::NOT_FOUND);
  // Nothing was stored, and the daemon goes on serving.
  const auto list = client_->ListCategories();
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list.response.categories_size(), 1);
  EXPECT_EQ(list.response.categories(0).views(), 1u);
  EXPECT_TRUE(client_->Recognize(Whole("chair/train/chair_0002.pcd")).ok());
}

}  // namespace
}  // namespace orthonet
