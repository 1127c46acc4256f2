// The learned memory on a real SQLite file: round trip, reopen, schema version, refusal of
// foreign files, retry-safe request ids, and concurrent writers from two connections.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>

#include "orthonet/storage/database.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;

class DatabaseTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::FreshTestDir("orthonet_db_test");
    path_ = (dir_ / "memory.db").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  static NewView View(float seed, std::size_t points = 4) {
    NewView v;
    v.descriptor = {seed, 1 - seed, 0.5f};
    for (std::size_t i = 0; i < points * 3; ++i) v.xyz.push_back(seed + static_cast<float>(i));
    v.frame_id = "camera";
    return v;
  }

  fs::path dir_;
  std::string path_;
};

TEST_F(DatabaseTest, CreatesSchemaAndRoundTripsViews) {
  auto db = Database::Open(path_);
  ASSERT_TRUE(db.ok()) << db.status().ToString();
  EXPECT_EQ((*db)->schema_version(), Database::kSchemaVersion);
  std::vector<NewView> views{View(0.1f), View(0.2f)};
  auto r = (*db)->InsertViews("mug", ViewSource::kTeach, "enc/1", views, "robot-a", "");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->created);
  EXPECT_EQ(r->view_ids.size(), 2u);
  EXPECT_EQ(r->category_views, 2u);
  auto r2 =
      (*db)->InsertViews("mug", ViewSource::kCorrect, "enc/1", std::vector{View(0.3f)}, "b", "");
  ASSERT_TRUE(r2.ok());
  EXPECT_FALSE(r2->created);
  EXPECT_EQ(r2->category_views, 3u);
  EXPECT_GT(r2->view_ids[0], r->view_ids[1]);

  std::vector<LoadedView> loaded;
  ASSERT_TRUE((*db)->ForEachView([&](LoadedView&& v) { loaded.push_back(std::move(v)); }).ok());
  ASSERT_EQ(loaded.size(), 3u);
  EXPECT_EQ(loaded[0].category, "mug");
  EXPECT_EQ(loaded[0].encoder, "enc/1");
  EXPECT_EQ(loaded[2].descriptor, View(0.3f).descriptor);

  auto cats = (*db)->ListCategories();
  ASSERT_TRUE(cats.ok());
  ASSERT_EQ(cats->size(), 1u);
  EXPECT_EQ((*cats)[0].views, 3u);
  EXPECT_EQ((*cats)[0].taught_views, 2u);
  EXPECT_EQ((*cats)[0].corrected_views, 1u);
}

TEST_F(DatabaseTest, SurvivesReopen) {
  std::vector<std::uint64_t> ids;
  {
    auto db = Database::Open(path_);
    ASSERT_TRUE(db.ok());
    ids = (*db)
              ->InsertViews("box", ViewSource::kTeach, "enc/1", std::vector{View(0.5f)}, "", "")
              ->view_ids;
  }
  auto db = Database::Open(path_);
  ASSERT_TRUE(db.ok());
  std::vector<LoadedView> loaded;
  ASSERT_TRUE((*db)->ForEachView([&](LoadedView&& v) { loaded.push_back(std::move(v)); }).ok());
  ASSERT_EQ(loaded.size(), 1u);
  EXPECT_EQ(loaded[0].id, ids[0]);
  EXPECT_EQ(loaded[0].category, "box");
  auto counts = (*db)->EncoderCounts();
  ASSERT_TRUE(counts.ok());
  EXPECT_EQ(counts->size(), 1u);
  EXPECT_EQ((*counts)[0].first, "enc/1");
}

TEST_F(DatabaseTest, RawCloudIsStoredForReencoding) {
  {
    auto db = Database::Open(path_);
    ASSERT_TRUE(db.ok());
    ASSERT_TRUE(
        (*db)
            ->InsertViews("box", ViewSource::kTeach, "e", std::vector{View(1, 1000)}, "", "")
            .ok());
  }
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &raw), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(raw, "SELECT length(cloud_xyz), n_points, frame_id FROM views", -1,
                               &st, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(st, 0), 1000 * 12);
  EXPECT_EQ(sqlite3_column_int(st, 1), 1000);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(st, 2)), "camera");
  sqlite3_finalize(st);
  sqlite3_close(raw);
}

TEST_F(DatabaseTest, RequestIdIsAppliedOnce) {
  auto db = Database::Open(path_);
  ASSERT_TRUE(db.ok());
  auto first =
      (*db)->InsertViews("mug", ViewSource::kTeach, "e", std::vector{View(0.1f)}, "", "req-1");
  auto again =
      (*db)->InsertViews("mug", ViewSource::kTeach, "e", std::vector{View(0.1f)}, "", "req-1");
  ASSERT_TRUE(first.ok() && again.ok());
  EXPECT_FALSE(first->replayed);
  EXPECT_TRUE(again->replayed);
  EXPECT_EQ(again->view_ids, first->view_ids);
  EXPECT_EQ(again->created, first->created);
  EXPECT_EQ(*(*db)->CountViews(), 1u);
  auto other =
      (*db)->InsertViews("box", ViewSource::kTeach, "e", std::vector{View(0.1f)}, "", "req-1");
  EXPECT_EQ(other.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(*(*db)->CountViews(), 1u);
}

TEST_F(DatabaseTest, RefusesAForeignSqliteFileAndLeavesItUntouched) {
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &raw), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(raw, "CREATE TABLE accounts(id INTEGER); INSERT INTO accounts VALUES (1);",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(raw);
  const auto before = fs::last_write_time(path_);
  const auto size = fs::file_size(path_);
  auto db = Database::Open(path_);
  EXPECT_EQ(db.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(db.status().message(), ::testing::HasSubstr("not an orthonet memory"));
  EXPECT_EQ(fs::last_write_time(path_), before);
  EXPECT_EQ(fs::file_size(path_), size);
  EXPECT_FALSE(fs::exists(path_ + "-wal"));
}

TEST_F(DatabaseTest, RefusesAFileThatIsNotSqlite) {
  { std::ofstream(path_) << std::string(4096, 'x'); }
  auto db = Database::Open(path_);
  EXPECT_EQ(db.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(db.status().message(), ::testing::HasSubstr("not a usable SQLite database"));
  EXPECT_EQ(fs::file_size(path_), 4096u);
}

TEST_F(DatabaseTest, RefusesANewerSchema) {
  { ASSERT_TRUE(Database::Open(path_).ok()); }
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &raw), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(raw, "UPDATE orthonet_schema SET version = 99", nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(raw);
  auto db = Database::Open(path_);
  EXPECT_EQ(db.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(db.status().message(), ::testing::HasSubstr("newer"));
}

TEST_F(DatabaseTest, ReadOnlyReadsEverythingRefusesEveryWriteAndNeverChangesTheFile) {
  std::uint64_t view_id = 0;
  {
    auto db = Database::Open(path_);
    ASSERT_TRUE(db.ok());
    view_id = (*db)
                  ->InsertViews("box", ViewSource::kTeach, "enc/1", std::vector{View(0.5f)}, "", "")
                  ->view_ids[0];
  }
  const auto before = fs::last_write_time(path_);
  const auto size = fs::file_size(path_);
  DatabaseOptions options;
  options.read_only = true;
  auto db = Database::Open(path_, options);
  ASSERT_TRUE(db.ok()) << db.status().ToString();
  EXPECT_TRUE((*db)->read_only());
  EXPECT_EQ((*db)->schema_version(), Database::kSchemaVersion);
  EXPECT_EQ(*(*db)->CountViews(), 1u);
  std::vector<LoadedView> loaded;
  ASSERT_TRUE((*db)->ForEachView([&](LoadedView&& v) { loaded.push_back(std::move(v)); }).ok());
  ASSERT_EQ(loaded.size(), 1u);
  EXPECT_EQ(loaded[0].descriptor, View(0.5f).descriptor);

  const std::vector<Status> writes = {
      (*db)
          ->InsertViews("new", ViewSource::kTeach, "enc/1", std::vector{View(0.1f)}, "", "")
          .status(),
      (*db)->DeleteCategory("box").status(),
      (*db)->DeleteView(view_id).status(),
      (*db)->RenameCategory("box", "crate").status(),
      (*db)
          ->Reencode("enc/2", [](const RawView&) { return StatusOr<std::vector<float>>({1.f}); })
          .status(),
  };
  for (const Status& s : writes) {
    EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition) << s.ToString();
    EXPECT_THAT(s.message(), ::testing::HasSubstr("read-only"));
  }
  EXPECT_EQ(*(*db)->CountViews(), 1u);
  std::move(db).value().reset();  // closed before the file is compared
  EXPECT_EQ(fs::last_write_time(path_), before);
  EXPECT_EQ(fs::file_size(path_), size);
}

TEST_F(DatabaseTest, ReadOnlyNeitherCreatesNorMigrates) {
  DatabaseOptions options;
  options.read_only = true;
  auto missing = Database::Open(path_, options);
  EXPECT_EQ(missing.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(missing.status().message(), ::testing::HasSubstr("does not exist"));
  EXPECT_FALSE(fs::exists(path_));
  // An empty SQLite file is not a memory to serve.
  { std::ofstream(path_).flush(); }
  auto empty = Database::Open(path_, options);
  EXPECT_EQ(empty.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(empty.status().message(), ::testing::HasSubstr("is empty"));
  EXPECT_EQ(fs::file_size(path_), 0u);
}

TEST_F(DatabaseTest, ReencodeReplacesEveryDescriptorOrNone) {
  auto db = Database::Open(path_);
  ASSERT_TRUE(db.ok());
  ASSERT_TRUE(
      (*db)
          ->InsertViews("a", ViewSource::kTeach, "old", std::vector{View(0.1f), View(0.2f)}, "", "")
          .ok());
  ASSERT_TRUE(
      (*db)->InsertViews("b", ViewSource::kTeach, "old", std::vector{View(0.3f)}, "", "").ok());
  // A failure half-way leaves the memory as it was.
  int calls = 0;
  auto failing = (*db)->Reencode("new", [&](const RawView&) -> StatusOr<std::vector<float>> {
    if (++calls == 2) return InvalidArgument("boom");
    return std::vector<float>{9, 9};
  });
  EXPECT_EQ(failing.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ((*(*db)->EncoderCounts())[0], (std::pair<std::string, std::uint64_t>{"old", 3}));
  // The encoder sees the raw cloud that was stored.
  auto n = (*db)->Reencode("new", [](const RawView& raw) -> StatusOr<std::vector<float>> {
    return std::vector<float>{raw.xyz[0], static_cast<float>(raw.xyz.size())};
  });
  ASSERT_TRUE(n.ok()) << n.status().ToString();
  EXPECT_EQ(*n, 3u);
  auto counts = (*db)->EncoderCounts();
  ASSERT_EQ(counts->size(), 1u);
  EXPECT_EQ((*counts)[0], (std::pair<std::string, std::uint64_t>{"new", 3}));
  std::vector<LoadedView> loaded;
  ASSERT_TRUE((*db)->ForEachView([&](LoadedView&& v) { loaded.push_back(std::move(v)); }).ok());
  EXPECT_EQ(loaded[2].descriptor, (std::vector<float>{0.3f, 12.0f}));
}

TEST_F(DatabaseTest, ConcurrentWritersOnTwoConnectionsWaitForEachOther) {
  // Two daemons sharing one file: each has its own connection; busy_timeout serialises them.
  auto a = Database::Open(path_), b = Database::Open(path_);
  ASSERT_TRUE(a.ok() && b.ok());
  constexpr int kPerWriter = 60;
  std::atomic<int> failures{0};
  auto writer = [&](Database& db, const std::string& category) {
    for (int i = 0; i < kPerWriter; ++i) {
      auto r =
          db.InsertViews(category, ViewSource::kTeach, "e", std::vector{View(0.1f, 50)}, "", "");
      if (!r.ok()) ++failures;
    }
  };
  std::thread t1(writer, std::ref(**a), "left"), t2(writer, std::ref(**b), "right");
  std::thread t3(writer, std::ref(**a), "left"), t4(writer, std::ref(**b), "right");
  t1.join();
  t2.join();
  t3.join();
  t4.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(*(*a)->CountViews(), 4u * kPerWriter);
  auto cats = (*b)->ListCategories();
  ASSERT_TRUE(cats.ok());
  ASSERT_EQ(cats->size(), 2u);
  EXPECT_EQ((*cats)[0].views, 2u * kPerWriter);
  EXPECT_EQ((*cats)[1].views, 2u * kPerWriter);
}

TEST_F(DatabaseTest, ForgetDeleteAndRenameSurviveReopen) {
  {
    auto db = Database::Open(path_);
    ASSERT_TRUE(db.ok());
    auto mug = (*db)->InsertViews("mug", ViewSource::kTeach, "e",
                                  std::vector{View(0.1f), View(0.2f)}, "a", "teach-mug");
    auto cup =
        (*db)->InsertViews("cup", ViewSource::kCorrect, "e", std::vector{View(0.3f)}, "b", "");
    auto bowl =
        (*db)->InsertViews("bowl", ViewSource::kTeach, "e", std::vector{View(0.4f)}, "c", "");
    ASSERT_TRUE(mug.ok() && cup.ok() && bowl.ok());

    auto shown = (*db)->GetCategory("mug");
    ASSERT_TRUE(shown.ok()) << shown.status().ToString();
    EXPECT_EQ(shown->first.views, 2u);
    ASSERT_EQ(shown->second.size(), 2u);
    EXPECT_EQ(shown->second[0].id, mug->view_ids[0]);
    EXPECT_EQ(shown->second[0].points, 4u);
    EXPECT_EQ(shown->second[0].client, "a");
    EXPECT_EQ(shown->second[0].request_id, "teach-mug");
    EXPECT_EQ((*db)->GetCategory("Mug").status().code(), StatusCode::kNotFound);

    // Merge cup into mug: 3 views under mug, cup gone.
    auto merged = (*db)->RenameCategory("cup", "mug");
    ASSERT_TRUE(merged.ok()) << merged.status().ToString();
    EXPECT_TRUE(merged->merged);
    EXPECT_EQ(merged->moved_views, 1u);
    EXPECT_EQ(merged->category_views, 3u);
    // Plain rename.
    auto renamed = (*db)->RenameCategory("bowl", "dish");
    ASSERT_TRUE(renamed.ok());
    EXPECT_FALSE(renamed->merged);
    EXPECT_EQ(renamed->category_views, 1u);
    EXPECT_EQ((*db)->RenameCategory("nothing", "x").status().code(), StatusCode::kNotFound);
    EXPECT_EQ((*db)->RenameCategory("mug", "mug").status().code(), StatusCode::kInvalidArgument);

    // Deleting the last view of a category removes the category.
    auto gone = (*db)->DeleteView(bowl->view_ids[0]);
    ASSERT_TRUE(gone.ok()) << gone.status().ToString();
    EXPECT_EQ(gone->category, "dish");
    EXPECT_EQ(gone->category_views, 0u);
    EXPECT_EQ((*db)->DeleteView(bowl->view_ids[0]).status().code(), StatusCode::kNotFound);
    auto one = (*db)->DeleteView(mug->view_ids[1]);
    ASSERT_TRUE(one.ok());
    EXPECT_EQ(one->category_views, 2u);
  }
  {
    auto db = Database::Open(path_);
    ASSERT_TRUE(db.ok());
    auto cats = (*db)->ListCategories();
    ASSERT_TRUE(cats.ok());
    ASSERT_EQ(cats->size(), 1u);
    EXPECT_EQ((*cats)[0].name, "mug");
    EXPECT_EQ((*cats)[0].views, 2u);
    EXPECT_EQ((*cats)[0].corrected_views, 1u);
    auto forgot = (*db)->DeleteCategory("mug");
    ASSERT_TRUE(forgot.ok());
    EXPECT_EQ(*forgot, 2u);
    EXPECT_EQ((*db)->DeleteCategory("mug").status().code(), StatusCode::kNotFound);
    EXPECT_EQ(*(*db)->CountViews(), 0u);
    // The forgotten category's request id no longer replays deleted view ids: it applies again.
    auto again = (*db)->InsertViews("mug", ViewSource::kTeach, "e", std::vector{View(0.5f)}, "a",
                                    "teach-mug");
    ASSERT_TRUE(again.ok());
    EXPECT_FALSE(again->replayed);
    EXPECT_EQ(again->category_views, 1u);
  }
}

}  // namespace
}  // namespace orthonet
