// Operations in process, on real parts (the GOOD encoder, SQLite memories in a temp folder, real
// ModelNet10 clouds): reads and backup, TrainClassifier's checks, --reencode (every view made
// again, or none on failure) and --copy-memory (everything, checked, into an empty memory only).
#include "app/operations.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "app/recognition_pipeline.h"
#include "modelnet_pcd.h"
#include "orthonet/core/encoders/encoder_factory.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class OperationsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::FreshTestDir("orthonet_operations_test");
    config_.encoder.kind = "good";
    config_.database = (dir_ / "memory.db").string();
    encoder_ = std::move(MakeEncoder(config_.encoder)).value();
    store_ = std::move(OpenMemoryStore(config_.database)).value();
    memory_ =
        std::move(LearnedMemory::Load(*store_, *encoder_, StoredFrames::kObject, config_.cleanup,
                                      config_.frame, DistanceKind::kChiSquared))
            .value();
    RecognitionPipeline pipeline(config_, *encoder_, nullptr);
    const CloudSource chairs[] = {testing::ModelNetPcdSource("chair/train/chair_0001.pcd"),
                                  testing::ModelNetPcdSource("chair/train/chair_0002.pcd")};
    const CloudSource tables[] = {testing::ModelNetPcdSource("table/train/table_0001.pcd")};
    ASSERT_TRUE(pipeline.Teach(*memory_, "chair", chairs, "", caller_).ok());
    ASSERT_TRUE(pipeline.Teach(*memory_, "table", tables, "", caller_).ok());
  }

  // Every stored view's encoder fingerprint, in id order.
  std::vector<std::string> Fingerprints(MemoryStore& store) const {
    std::vector<std::string> out;
    for (const char* name : {"chair", "table"}) {
      auto category = store.GetCategory(name);
      EXPECT_TRUE(category.ok()) << category.status().ToString();
      if (!category.ok()) continue;
      for (const ViewRecord& v : category->second) out.push_back(v.encoder);
    }
    return out;
  }

  fs::path dir_;
  ServerConfig config_;
  std::unique_ptr<Encoder> encoder_;
  std::unique_ptr<MemoryStore> store_;
  std::unique_ptr<LearnedMemory> memory_;
  Caller caller_{.client = "test"};
};

TEST_F(OperationsTest, ReadsWhatIsStored) {
  Operations operations(config_, *store_);
  StatusOr<std::vector<CategoryRecord>> categories = operations.ListCategories();
  ASSERT_TRUE(categories.ok()) << categories.status().ToString();
  ASSERT_EQ(categories->size(), 2u);
  EXPECT_EQ((*categories)[0].name, "chair");
  EXPECT_EQ((*categories)[0].views, 2u);
  auto chair = operations.GetCategory("chair");
  ASSERT_TRUE(chair.ok());
  EXPECT_EQ(chair->second.size(), 2u);
  EXPECT_EQ(chair->second[0].client, "test");
  EXPECT_EQ(operations.GetCategory("").status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(operations.GetCategory("sofa").status().code(), StatusCode::kNotFound);
  const StoreFacts facts = operations.Facts();
  EXPECT_EQ(facts.backend, "sqlite");
  EXPECT_GT(facts.bytes, 0u);
  EXPECT_FALSE(facts.read_only);
}

TEST_F(OperationsTest, BackupWritesBesideTheDatabaseAndRefusesUnsafeNames) {
  Operations operations(config_, *store_);
  EXPECT_EQ(operations.backup_dir(), fs::absolute(dir_).string());
  StatusOr<BackupWritten> written = operations.Backup("copy.db");
  ASSERT_TRUE(written.ok()) << written.status().ToString();
  EXPECT_EQ(written->path, (fs::absolute(dir_) / "copy.db").string());
  EXPECT_TRUE(fs::exists(written->path));
  EXPECT_GT(written->bytes, 0u);
  // A dated name when none is given.
  StatusOr<BackupWritten> dated = operations.Backup("");
  ASSERT_TRUE(dated.ok()) << dated.status().ToString();
  EXPECT_THAT(dated->path, HasSubstr("orthonet-backup-"));
  for (const std::string& bad :
       std::vector<std::string>{"../escape.db", ".hidden", "a/b.db", std::string(129, 'x')}) {
    StatusOr<BackupWritten> refused = operations.Backup(bad);
    EXPECT_EQ(refused.status().code(), StatusCode::kInvalidArgument) << bad;
    EXPECT_THAT(refused.status().message(), HasSubstr("at most 128 characters"));
  }
  // An existing file is never overwritten.
  EXPECT_FALSE(operations.Backup("copy.db").ok());
}

TEST_F(OperationsTest, TrainClassifierRefusesContradictionsAndUnknownFrames) {
  Operations operations(config_, *store_);
  ClassifierTrainingRequest both;
  both.linear = true;
  both.hidden_layers = {16};
  EXPECT_EQ(operations.TrainClassifier(*memory_, both).status().code(),
            StatusCode::kInvalidArgument);
  ClassifierTrainingRequest every;
  every.frames = "every";
  StatusOr<HeadTraining> refused = operations.TrainClassifier(*memory_, every);
  EXPECT_EQ(refused.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(refused.status().message(), HasSubstr("own"));
  EXPECT_FALSE(memory_->head().status().ready);
}

TEST_F(OperationsTest, ReencodeMakesEveryViewAgainUnderTheNewFingerprint) {
  const std::vector<std::string> before = Fingerprints(*store_);
  ASSERT_EQ(before.size(), 3u);
  // The same encoder storing every view under all four sign choices: another fingerprint.
  ServerConfig all_signs = config_;
  all_signs.stored_frames = StoredFrames::kAllSigns;
  StatusOr<std::uint64_t> n = Operations::Reencode(all_signs, *encoder_, *store_);
  ASSERT_TRUE(n.ok()) << n.status().ToString();
  EXPECT_EQ(*n, 3u);
  const std::string expected = MemoryFingerprint(encoder_->fingerprint(), StoredFrames::kAllSigns,
                                                 all_signs.cleanup, all_signs.frame);
  EXPECT_NE(expected, before.front());
  for (const std::string& f : Fingerprints(*store_)) EXPECT_EQ(f, expected);
  // The memory loads under the new settings and still answers.
  StatusOr<std::unique_ptr<LearnedMemory>> reloaded =
      LearnedMemory::Load(*store_, *encoder_, StoredFrames::kAllSigns, all_signs.cleanup,
                          all_signs.frame, DistanceKind::kChiSquared);
  ASSERT_TRUE(reloaded.ok()) << reloaded.status().ToString();
  RecognitionPipeline pipeline(all_signs, *encoder_, nullptr);
  StatusOr<ObjectAnswer> r = pipeline.Recognize(
      **reloaded, testing::ModelNetPcdSource("chair/train/chair_0001.pcd"), 0, caller_);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->classification.category, "chair");
}

TEST_F(OperationsTest, AReencodeThatFailsChangesNothing) {
  const std::vector<std::string> before = Fingerprints(*store_);
  // Settings under which no view can be framed: the first view fails, and nothing is written.
  ServerConfig bad = config_;
  bad.frame.up = Eigen::Vector3d::Zero();  // an up of zero length: every frame is refused
  StatusOr<std::uint64_t> n = Operations::Reencode(bad, *encoder_, *store_);
  ASSERT_FALSE(n.ok());
  EXPECT_THAT(n.status().message(), HasSubstr("the memory is unchanged"));
  EXPECT_EQ(Fingerprints(*store_), before);
}

TEST_F(OperationsTest, CopyMovesTheWholeMemoryIntoAnEmptyOneOnly) {
  const std::string copy = (dir_ / "copy.db").string();
  StatusOr<MemoryDigest> copied = Operations::CopyBetween(config_.database, copy);
  ASSERT_TRUE(copied.ok()) << copied.status().ToString();
  EXPECT_EQ(copied->categories, 2u);
  EXPECT_EQ(copied->views, 3u);
  std::unique_ptr<MemoryStore> target = std::move(OpenMemoryStore(copy)).value();
  EXPECT_EQ(Fingerprints(*target), Fingerprints(*store_));
  // Copying again into the now non-empty memory is refused and leaves it as it is.
  StatusOr<MemoryDigest> again = Operations::CopyBetween(config_.database, copy);
  EXPECT_FALSE(again.ok());
  EXPECT_EQ(*target->CountViews(), 3u);
  // A source that does not exist is refused (it is opened read-only, never created).
  EXPECT_FALSE(
      Operations::CopyBetween((dir_ / "missing.db").string(), (dir_ / "other.db").string()).ok());
  EXPECT_FALSE(fs::exists(dir_ / "missing.db"));
}

}  // namespace
}  // namespace orthonet
