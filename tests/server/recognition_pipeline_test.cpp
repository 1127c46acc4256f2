// RecognitionPipeline in process, on real parts: the GOOD encoder, an SQLite memory in a temp
// folder and real ModelNet10 clouds. Teach stores and is recognized, Correct by view id and by
// cloud, retries with a request id store nothing twice, and bad requests are refused before
// anything is stored.
#include "app/recognition_pipeline.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>

#include "modelnet_pcd.h"
#include "orthonet/core/encoders/encoder_factory.h"
#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/geometry/visible_points.h"
#include "pipeline_fixture.h"
#include "shared_data.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class RecognitionTest : public testing::PipelineFixture {
 protected:
  RecognitionTest() : PipelineFixture("orthonet_recognition_test") {}
};

TEST_F(RecognitionTest, ATaughtObjectIsRecognizedAndItsViewIsOnDisk) {
  const CloudSource chairs[] = {testing::ModelNetPcdSource("chair/train/chair_0001.pcd"),
                                testing::ModelNetPcdSource("chair/train/chair_0002.pcd")};
  StatusOr<InsertResult> taught = recognition_->Teach(*memory_, "chair", chairs, "", caller_);
  ASSERT_TRUE(taught.ok()) << taught.status().ToString();
  EXPECT_TRUE(taught->created);
  EXPECT_EQ(taught->view_ids.size(), 2u);
  const CloudSource table[] = {testing::ModelNetPcdSource("table/train/table_0001.pcd")};
  ASSERT_TRUE(recognition_->Teach(*memory_, "table", table, "", caller_).ok());
  EXPECT_EQ(StoredViews(), 3u);

  StatusOr<ObjectAnswer> r = recognition_->Recognize(
      *memory_, testing::ModelNetPcdSource("chair/train/chair_0001.pcd"), 0, caller_);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->classification.category, "chair");
  EXPECT_TRUE(r->classification.known);
  EXPECT_EQ(r->classification.candidates.front().view_id, taught->view_ids[0]);
  EXPECT_EQ(r->points, 1024u);
  EXPECT_EQ(r->view_id.size(), 32u);
  // The view's client is stored with it.
  auto category = store_->GetCategory("chair");
  ASSERT_TRUE(category.ok());
  EXPECT_EQ(category->second[0].client, "test");
}

// Stray points are cleaned away before the frame, and the view is stored as it was received, so
// that --reencode can clean it again under other settings.
TEST_F(RecognitionTest, AViewIsDescribedCleanedAndStoredAsReceived) {
  const CloudSource with_stray = [] {
    StatusOr<PointCloud> c = LoadPcdFile(testing::ModelNetPath("chair/train/chair_0001.pcd"));
    for (int i = 0; i < 30; ++i) c->points.emplace_back(200.0f + i, 5.0f * (i % 3), 7.0f * (i % 5));
    return c;
  };
  const CloudSource clean[] = {testing::ModelNetPcdSource("chair/train/chair_0001.pcd")};
  ASSERT_TRUE(recognition_->Teach(*memory_, "chair", clean, "", caller_).ok());
  const CloudSource stray[] = {with_stray};
  ASSERT_TRUE(recognition_->Teach(*memory_, "chair", stray, "", caller_).ok());
  auto category = store_->GetCategory("chair");
  ASSERT_TRUE(category.ok());
  ASSERT_EQ(category->second.size(), 2u);
  EXPECT_EQ(category->second[1].points, 1054u);

  StatusOr<ObjectAnswer> r = recognition_->Recognize(*memory_, with_stray, 0, caller_);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->points, 1054u);
  EXPECT_EQ(r->points_used, 1024u);
  // Described without the stray points: the clean view is as near as the one taught with them.
  EXPECT_NEAR(r->classification.distance, 0.0f, 1e-6f);
  EXPECT_EQ(r->classification.candidates.size(), 1u);
}

// A complete model taught with camera views is stored as itself and as what a camera sees of it
// from above; a view a camera sees then lies nearer to the memory than to the model alone.
TEST_F(RecognitionTest, ACompleteModelTaughtWithCameraViewsMatchesWhatACameraSees) {
  const CloudSource chair[] = {testing::ModelNetPcdSource("chair/train/chair_0001.pcd")};
  StatusOr<InsertResult> alone = recognition_->Teach(*memory_, "alone", chair, "", caller_);
  ASSERT_TRUE(alone.ok());
  StatusOr<InsertResult> taught =
      recognition_->Teach(*memory_, "with-views", chair, "", caller_, 4);
  ASSERT_TRUE(taught.ok()) << taught.status().ToString();
  EXPECT_EQ(taught->view_ids.size(), 5u);
  // A camera above and to the side sees part of the chair. (With no camera views stored, the two
  // categories hold the same view and the tie goes to "alone" by name.)
  const CloudSource seen = [] {
    StatusOr<PointCloud> c = LoadPcdFile(testing::ModelNetPath("chair/train/chair_0001.pcd"));
    return VisiblePart(*c, Eigen::Vector3d(40, -35, 30));
  };
  StatusOr<ObjectAnswer> r = recognition_->Recognize(*memory_, seen, 0, caller_);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_LT(r->points, 1024u);
  EXPECT_EQ(r->classification.candidates.front().category, "with-views");
  const CloudSource too_many[] = {testing::ModelNetPcdSource("chair/train/chair_0001.pcd")};
  StatusOr<InsertResult> refused =
      recognition_->Teach(*memory_, "chair", too_many, "", caller_, 17);
  ASSERT_FALSE(refused.ok());
  EXPECT_THAT(refused.status().message(), HasSubstr("at most 16"));
}

TEST_F(RecognitionTest, CorrectStoresARecentViewByItsIdWithoutItsCloud) {
  const CloudSource chair[] = {testing::ModelNetPcdSource("chair/train/chair_0001.pcd")};
  ASSERT_TRUE(recognition_->Teach(*memory_, "chair", chair, "", caller_).ok());
  StatusOr<ObjectAnswer> r = recognition_->Recognize(
      *memory_, testing::ModelNetPcdSource("table/train/table_0001.pcd"), 0, caller_);
  ASSERT_TRUE(r.ok());
  StatusOr<InsertResult> corrected =
      recognition_->Correct(*memory_, "table", r->view_id, nullptr, "", caller_);
  ASSERT_TRUE(corrected.ok()) << corrected.status().ToString();
  EXPECT_TRUE(corrected->created);
  EXPECT_EQ(corrected->category_views, 1u);
  auto table = store_->GetCategory("table");
  ASSERT_TRUE(table.ok());
  ASSERT_EQ(table->second.size(), 1u);
  EXPECT_EQ(table->second[0].source, ViewSource::kCorrect);
  EXPECT_EQ(table->second[0].points, 1024u);
  // The same table is now recognized as one.
  StatusOr<ObjectAnswer> again = recognition_->Recognize(
      *memory_, testing::ModelNetPcdSource("table/train/table_0001.pcd"), 0, caller_);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->classification.category, "table");
}

TEST_F(RecognitionTest, CorrectByCloudAndTheErrorsOfACorrectWithNeither) {
  const CloudSource cloud = testing::ModelNetPcdSource("table/train/table_0002.pcd");
  StatusOr<InsertResult> corrected =
      recognition_->Correct(*memory_, "table", "", &cloud, "", caller_);
  ASSERT_TRUE(corrected.ok()) << corrected.status().ToString();
  EXPECT_EQ(StoredViews(), 1u);
  // An expired or unknown view id with no cloud to fall back on.
  StatusOr<InsertResult> unknown = recognition_->Correct(
      *memory_, "table", "0123456789abcdef0123456789abcdef", nullptr, "", caller_);
  EXPECT_EQ(unknown.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(unknown.status().message(), HasSubstr("resend the object in cloud"));
  // ...with the cloud it is stored from the cloud.
  ASSERT_TRUE(
      recognition_
          ->Correct(*memory_, "table", "0123456789abcdef0123456789abcdef", &cloud, "", caller_)
          .ok());
  EXPECT_EQ(recognition_->Correct(*memory_, "table", "", nullptr, "", caller_).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(StoredViews(), 2u);
}

TEST_F(RecognitionTest, RetriesWithARequestIdStoreNothingTwice) {
  const CloudSource chair[] = {testing::ModelNetPcdSource("chair/train/chair_0001.pcd")};
  StatusOr<InsertResult> first = recognition_->Teach(*memory_, "chair", chair, "teach-1", caller_);
  StatusOr<InsertResult> retry = recognition_->Teach(*memory_, "chair", chair, "teach-1", caller_);
  ASSERT_TRUE(first.ok() && retry.ok());
  EXPECT_FALSE(first->replayed);
  EXPECT_TRUE(retry->replayed);
  EXPECT_EQ(retry->view_ids, first->view_ids);
  StatusOr<ObjectAnswer> r = recognition_->Recognize(
      *memory_, testing::ModelNetPcdSource("chair/train/chair_0002.pcd"), 0, caller_);
  ASSERT_TRUE(r.ok());
  StatusOr<InsertResult> c1 =
      recognition_->Correct(*memory_, "chair", r->view_id, nullptr, "correct-1", caller_);
  StatusOr<InsertResult> c2 =
      recognition_->Correct(*memory_, "chair", r->view_id, nullptr, "correct-1", caller_);
  ASSERT_TRUE(c1.ok() && c2.ok());
  EXPECT_TRUE(c2->replayed);
  EXPECT_EQ(c2->view_ids, c1->view_ids);
  EXPECT_EQ(StoredViews(), 2u);
  EXPECT_EQ(memory_->Counts().views, 2u);
}

TEST_F(RecognitionTest, BadRequestsAreRefusedBeforeAnythingIsDecodedOrStored) {
  int decodes = 0;
  const CloudSource chair[] = {testing::ModelNetPcdSource("chair/train/chair_0001.pcd", &decodes)};
  EXPECT_EQ(recognition_->Teach(*memory_, "", chair, "", caller_).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(
      recognition_->Teach(*memory_, "chair", chair, std::string(129, 'r'), caller_).status().code(),
      StatusCode::kInvalidArgument);
  EXPECT_EQ(recognition_->Teach(*memory_, "chair", {}, "", caller_).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(decodes, 0);
  // One bad view among good ones: nothing is stored, and the message names it.
  const CloudSource mixed[] = {testing::ModelNetPcdSource("chair/train/chair_0001.pcd"),
                               [] { return StatusOr<PointCloud>(PointCloud{}); }};
  StatusOr<InsertResult> r = recognition_->Teach(*memory_, "chair", mixed, "", caller_);
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(r.status().message(), HasSubstr("views[1]"));
  EXPECT_THAT(r.status().message(), HasSubstr("nothing was stored"));
  // A caller that has gone gets nothing stored.
  Caller gone = caller_;
  gone.cancelled = [] { return true; };
  EXPECT_EQ(recognition_->Teach(*memory_, "chair", chair, "", gone).status().code(),
            StatusCode::kDeadlineExceeded);
  EXPECT_EQ(StoredViews(), 0u);
}

TEST_F(RecognitionTest, ACallerWhoseDeadlinePassedGetsNothingStored) {
  Caller late = caller_;
  late.deadline = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  const CloudSource chair[] = {testing::ModelNetPcdSource("chair/train/chair_0001.pcd")};
  EXPECT_EQ(recognition_->Teach(*memory_, "chair", chair, "", late).status().code(),
            StatusCode::kDeadlineExceeded);
  const CloudSource cloud = testing::ModelNetPcdSource("chair/train/chair_0001.pcd");
  EXPECT_EQ(recognition_->Correct(*memory_, "chair", "", &cloud, "", late).status().code(),
            StatusCode::kDeadlineExceeded);
  EXPECT_EQ(StoredViews(), 0u);
}

TEST_F(RecognitionTest, UnderAllSignsACorrectOfARecentViewStoresAllFourFrames) {
  auto store = std::move(OpenMemoryStore((dir_ / "all-signs.db").string())).value();
  auto memory =
      std::move(LearnedMemory::Load(*store, *encoder_, StoredFrames::kAllSigns, config_.cleanup,
                                    config_.frame, DistanceKind::kChiSquared))
          .value();
  StatusOr<ObjectAnswer> r = recognition_->Recognize(
      *memory, testing::ModelNetPcdSource("table/train/table_0001.pcd"), 0, caller_);
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(recognition_->Correct(*memory, "table", r->view_id, nullptr, "", caller_).ok());
  std::vector<LoadedView> views;
  ASSERT_TRUE(store->ForEachView([&](LoadedView&& v) { views.push_back(std::move(v)); }).ok());
  ASSERT_EQ(views.size(), 1u);
  EXPECT_EQ(views[0].descriptor.size(), 4 * encoder_->dimension());
  // Its own frame's descriptor is the one its Recognize encoded: the same cloud is found at 0.
  StatusOr<ObjectAnswer> again = recognition_->Recognize(
      *memory, testing::ModelNetPcdSource("table/train/table_0001.pcd"), 0, caller_);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->classification.category, "table");
  EXPECT_FLOAT_EQ(again->classification.distance, 0.0f);
}

}  // namespace
}  // namespace orthonet
