// LearnedMemory following another process's writes through the change log, in process: two
// memories on one SQLite file (what two daemons on one file are), the GOOD encoder's size of
// descriptors. One writes, the other catches up change by change (teach, rename, delete, forget),
// ends at the writer's version, and a store replaced by an older memory is read again, not
// skipped.
#include "app/learned_memory.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>

#include "orthonet/core/encoders/encoder_factory.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;

class LearnedMemoryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::FreshTestDir("orthonet_learned_memory_test");
    EncoderSettings config;
    config.kind = "good";
    encoder_ = std::move(MakeEncoder(config)).value();
  }
  std::unique_ptr<MemoryStore> Store(const std::string& name = "memory.db") {
    return std::move(OpenMemoryStore((dir_ / name).string())).value();
  }
  std::unique_ptr<LearnedMemory> Memory(MemoryStore& store) {
    return std::move(LearnedMemory::Load(store, *encoder_, StoredFrames::kObject, CleanupOptions{},
                                         FrameOptions{}, DistanceKind::kChiSquared))
        .value();
  }
  // A view whose descriptor is all `value` (what the memory compares; no cloud is needed).
  std::vector<NewView> View(float value) const {
    NewView v;
    v.descriptor.assign(encoder_->dimension(), value);
    v.xyz = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    return {v};
  }
  std::string Nearest(const LearnedMemory& m, float value) const {
    std::vector<float> q(encoder_->dimension(), value);
    return m.Classify(q, 3, 0, 1, VoteRule::kMajority).category;
  }

  fs::path dir_;
  std::unique_ptr<Encoder> encoder_;
};

TEST_F(LearnedMemoryTest, AFollowerReplaysEveryChangeInOrderAndEndsAtTheWritersVersion) {
  auto writer_store = Store(), follower_store = Store();
  auto writer = Memory(*writer_store), follower = Memory(*follower_store);
  auto mug = writer->Store("mug", ViewSource::kTeach, View(0.1f), "", "");
  auto bowl = writer->Store("bowl", ViewSource::kTeach, View(0.5f), "", "");
  ASSERT_TRUE(mug.ok() && bowl.ok());
  EXPECT_EQ(writer->version(), 2u);
  EXPECT_EQ(follower->version(), 0u);
  auto applied = follower->CatchUp();
  ASSERT_TRUE(applied.ok()) << applied.status().ToString();
  EXPECT_EQ(*applied, 2u);
  EXPECT_EQ(follower->version(), 2u);
  EXPECT_EQ(follower->Counts().views, 2u);
  EXPECT_EQ(Nearest(*follower, 0.1f), "mug");

  ASSERT_TRUE(writer->RenameCategory("mug", "cup").ok());
  ASSERT_TRUE(writer->Store("cup", ViewSource::kTeach, View(0.2f), "", "").ok());
  ASSERT_TRUE(writer->DeleteView(mug->view_ids[0]).ok());
  ASSERT_TRUE(writer->ForgetCategory("bowl").ok());
  EXPECT_TRUE(*follower->WaitForChange(std::chrono::milliseconds(0)));
  EXPECT_EQ(*follower->CatchUp(), 4u);
  EXPECT_EQ(follower->version(), writer->version());
  EXPECT_EQ(follower->Counts().views, 1u);
  EXPECT_EQ(follower->Counts().categories, 1u);
  EXPECT_EQ(Nearest(*follower, 0.5f), "cup");  // bowl is gone, the cup taught after the rename
  EXPECT_EQ(*follower->CatchUp(), 0u);         // nothing new

  // The follower's own write lands between: versions stay in step on both sides.
  auto own = follower->Store("box", ViewSource::kTeach, View(0.9f), "", "");
  ASSERT_TRUE(own.ok());
  EXPECT_EQ(own->version, 7u);
  EXPECT_EQ(follower->version(), 7u);
  EXPECT_EQ(*writer->CatchUp(), 1u);
  EXPECT_EQ(Nearest(*writer, 0.9f), "box");
  EXPECT_TRUE(follower->WaitForVersion(7, std::chrono::steady_clock::now()));
}

TEST_F(LearnedMemoryTest, AMemoryReplacedByAnOlderOneIsReadAgainNotSkipped) {
  auto store = Store();
  auto memory = Memory(*store);
  ASSERT_TRUE(memory->Store("mug", ViewSource::kTeach, View(0.1f), "", "").ok());
  ASSERT_TRUE(memory->Store("bowl", ViewSource::kTeach, View(0.5f), "", "").ok());
  ASSERT_TRUE(memory->Store("can", ViewSource::kTeach, View(0.9f), "", "").ok());
  EXPECT_EQ(memory->version(), 3u);
  // Behind the daemon's back the memory becomes one at version 1 (what a backup restored in
  // place, or a promoted standby that missed the last two commits, looks like).
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open((dir_ / "memory.db").c_str(), &raw), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(raw,
                         "DELETE FROM views WHERE id > 1; DELETE FROM categories WHERE id > 1; "
                         "DELETE FROM changes WHERE seq > 1",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(raw);
  // Its next write is version 2, which this daemon would otherwise take for one it has.
  auto other_store = Store();
  auto other = Memory(*other_store);
  ASSERT_TRUE(other->Store("box", ViewSource::kTeach, View(0.7f), "", "").ok());
  ASSERT_TRUE(memory->CatchUp().ok());
  EXPECT_EQ(memory->version(), 2u);
  EXPECT_EQ(memory->Counts().views, 2u);
  EXPECT_EQ(Nearest(*memory, 0.9f), "box");  // can and bowl went with the old memory
}

}  // namespace
}  // namespace orthonet
