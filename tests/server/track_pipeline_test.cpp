// Tracks through RecognitionPipeline, on real parts (the GOOD encoder, an SQLite memory, ModelNet10
// clouds seen partially from several viewpoints): a track answers from all its views and follows
// the memory as it is taught; Teach and Correct by track store its key views on disk; an unknown
// track, a bad id and a Correct naming two things store nothing.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "app/recognition_pipeline.h"
#include "orthonet/core/encoders/encoder_factory.h"
#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/geometry/visible_points.h"
#include "pipeline_fixture.h"
#include "shared_data.h"
#include "test_dir.h"

namespace orthonet {
namespace {

using ::testing::HasSubstr;

// What a camera sees of a ModelNet object from `count` viewpoints above it.
std::vector<CloudSource> PartialViews(const std::string& relative, std::size_t count) {
  const PointCloud whole = LoadPcdFile(testing::ModelNetPath(relative)).value();
  std::vector<CloudSource> views;
  for (const Eigen::Vector3d& eye : HemisphereViewpoints(whole, count)) {
    PointCloud part = VisiblePart(whole, eye);
    views.push_back([part] { return StatusOr<PointCloud>(part); });
  }
  return views;
}

CloudSource Whole(const std::string& relative) {
  const std::string path = testing::ModelNetPath(relative);
  return [path] { return LoadPcdFile(path); };
}

class TrackPipelineTest : public testing::PipelineFixture {
 protected:
  TrackPipelineTest() : PipelineFixture("orthonet_track_pipeline_test") {}
  void Configure(ServerConfig& config) override {
    config.track_key_views = 3;
    config.unknown_distance = 0.0f;  // no open set here: answers are the nearest category's
  }

  void TeachWhole(const std::string& category, const std::vector<std::string>& files) {
    std::vector<CloudSource> views;
    for (const std::string& f : files) views.push_back(Whole(f));
    ASSERT_TRUE(recognition_->Teach(*memory_, category, views, "", caller_).ok());
  }
};

TEST_F(TrackPipelineTest, ATrackAnswersFromAllItsViewsAndFollowsTheMemory) {
  TeachWhole("chair", {"chair/train/chair_0001.pcd", "chair/train/chair_0002.pcd"});
  const std::vector<CloudSource> table = PartialViews("table/train/table_0001.pcd", 4);
  // Only chairs are known: the track says chair, from one view and then from two.
  for (std::size_t i = 0; i < 2; ++i) {
    StatusOr<ObjectAnswer> r = recognition_->Recognize(*memory_, table[i], 0, caller_, "t1");
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    ASSERT_TRUE(r->track.has_value());
    EXPECT_EQ(r->track->track_id, "t1");
    EXPECT_EQ(r->track->views, i + 1);
    EXPECT_EQ(r->track->classification.category, "chair");
    EXPECT_FALSE(r->track->restarted);
  }
  // Once tables are taught, the views already in the track are scored again: all say table.
  TeachWhole("table", {"table/train/table_0001.pcd"});
  StatusOr<ObjectAnswer> r = recognition_->Recognize(*memory_, table[2], 0, caller_, "t1");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->track->views, 3u);
  EXPECT_EQ(r->track->classification.category, "table");
  ASSERT_EQ(r->track->classification.candidates.size(), 2u);
  EXPECT_EQ(r->track->classification.candidates[1].category, "chair");
  // Its table distance is the mean over the three views (not the last view's alone).
  double mean = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    StatusOr<ObjectAnswer> alone = recognition_->Recognize(*memory_, table[i], 0, caller_);
    ASSERT_TRUE(alone.ok());
    for (const Neighbour& n : alone->classification.candidates) {
      if (n.category == "table") mean += n.distance / 3.0;
    }
  }
  EXPECT_NEAR(r->track->classification.candidates[0].distance, mean, 1e-4);
  // Without a track_id there is no track answer; another id is another track.
  StatusOr<ObjectAnswer> plain = recognition_->Recognize(*memory_, table[3], 0, caller_);
  ASSERT_TRUE(plain.ok());
  EXPECT_FALSE(plain->track.has_value());
  StatusOr<ObjectAnswer> other = recognition_->Recognize(*memory_, table[3], 0, caller_, "t2");
  ASSERT_TRUE(other.ok());
  EXPECT_EQ(other->track->views, 1u);
  EXPECT_EQ(recognition_->track_usage().tracks, 2u);
  EXPECT_EQ(recognition_->track_usage().views, 4u);
}

// A view sent in a track gets the answer it gets alone (from the scan that also scores it for
// the track).
TEST_F(TrackPipelineTest, AViewInATrackIsAnsweredAsItIsAlone) {
  TeachWhole("chair", {"chair/train/chair_0001.pcd", "chair/train/chair_0002.pcd"});
  TeachWhole("table", {"table/train/table_0001.pcd"});
  for (const CloudSource& v : PartialViews("chair/train/chair_0003.pcd", 3)) {
    StatusOr<ObjectAnswer> alone = recognition_->Recognize(*memory_, v, 0, caller_);
    StatusOr<ObjectAnswer> tracked = recognition_->Recognize(*memory_, v, 0, caller_, "c3");
    ASSERT_TRUE(alone.ok() && tracked.ok());
    const Classification& a = alone->classification;
    const Classification& t = tracked->classification;
    EXPECT_EQ(t.category, a.category);
    EXPECT_EQ(t.known, a.known);
    EXPECT_FLOAT_EQ(t.distance, a.distance);
    EXPECT_FLOAT_EQ(t.confidence, a.confidence);
    ASSERT_EQ(t.candidates.size(), a.candidates.size());
    for (std::size_t i = 0; i < a.candidates.size(); ++i) {
      EXPECT_EQ(t.candidates[i].category, a.candidates[i].category);
      EXPECT_EQ(t.candidates[i].view_id, a.candidates[i].view_id);
      EXPECT_FLOAT_EQ(t.candidates[i].distance, a.candidates[i].distance);
    }
  }
}

TEST_F(TrackPipelineTest, TeachAndCorrectByTrackStoreItsKeyViewsOnDisk) {
  TeachWhole("chair", {"chair/train/chair_0001.pcd"});
  const std::vector<CloudSource> sofa = PartialViews("sofa/train/sofa_0001.pcd", 6);
  for (const CloudSource& v : sofa) {
    ASSERT_TRUE(recognition_->Recognize(*memory_, v, 0, caller_, "sofa-turning").ok());
  }
  // The same view sent again is not another key view.
  ASSERT_TRUE(recognition_->Recognize(*memory_, sofa[0], 0, caller_, "sofa-turning").ok());
  StatusOr<InsertResult> taught =
      recognition_->Teach(*memory_, "sofa", {}, "", caller_, 0, {}, "sofa-turning");
  ASSERT_TRUE(taught.ok()) << taught.status().ToString();
  EXPECT_TRUE(taught->created);
  EXPECT_EQ(taught->view_ids.size(), 3u);  // track_key_views
  auto stored = store_->GetCategory("sofa");
  ASSERT_TRUE(stored.ok());
  ASSERT_EQ(stored->second.size(), 3u);
  EXPECT_EQ(stored->second[0].source, ViewSource::kTeach);

  // A track of tables answered as something else is corrected in one call.
  const std::vector<CloudSource> table = PartialViews("table/train/table_0002.pcd", 3);
  for (const CloudSource& v : table) {
    ASSERT_TRUE(recognition_->Recognize(*memory_, v, 0, caller_, "table-7").ok());
  }
  StatusOr<InsertResult> corrected =
      recognition_->Correct(*memory_, "table", "", nullptr, "", caller_, "table-7");
  ASSERT_TRUE(corrected.ok()) << corrected.status().ToString();
  EXPECT_EQ(corrected->view_ids.size(), 3u);
  auto tables = store_->GetCategory("table");
  ASSERT_TRUE(tables.ok());
  EXPECT_EQ(tables->second[0].source, ViewSource::kCorrect);
  StatusOr<ObjectAnswer> again = recognition_->Recognize(*memory_, table[0], 0, caller_);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->classification.category, "table");
}

TEST_F(TrackPipelineTest, AnUnknownTrackABadIdOrTwoSourcesStoreNothing) {
  TeachWhole("chair", {"chair/train/chair_0001.pcd"});
  const std::uint64_t before = StoredViews();
  StatusOr<InsertResult> unknown =
      recognition_->Teach(*memory_, "sofa", {}, "", caller_, 0, {}, "never-seen");
  EXPECT_EQ(unknown.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(unknown.status().message(), HasSubstr("never-seen"));
  EXPECT_THAT(unknown.status().message(), HasSubstr("nothing was stored"));
  EXPECT_EQ(recognition_->Correct(*memory_, "sofa", "", nullptr, "", caller_, "never-seen")
                .status()
                .code(),
            StatusCode::kNotFound);

  int decodes = 0;
  const CloudSource counted = [&decodes] {
    ++decodes;
    return LoadPcdFile(testing::ModelNetPath("chair/train/chair_0002.pcd"));
  };
  StatusOr<ObjectAnswer> bad = recognition_->Recognize(*memory_, counted, 0, caller_, "a b");
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(bad.status().message(), HasSubstr("track_id"));
  EXPECT_EQ(decodes, 0);

  StatusOr<ObjectAnswer> r = recognition_->Recognize(*memory_, counted, 0, caller_, "t");
  ASSERT_TRUE(r.ok());
  StatusOr<InsertResult> two =
      recognition_->Correct(*memory_, "sofa", r->view_id, nullptr, "", caller_, "t");
  EXPECT_EQ(two.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(two.status().message(), HasSubstr("one of"));
  EXPECT_EQ(StoredViews(), before);
}

}  // namespace
}  // namespace orthonet
