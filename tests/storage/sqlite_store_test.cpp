// The SQLite backend's own behaviour, below the MemoryStore interface: the raw cloud in its
// table, refusal of foreign or newer files (left untouched), an empty file opened read-only.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <fstream>

#include "sqlite/sqlite_store.h"
#include "store_test_views.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;
using testing::View;

class SqliteStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::FreshTestDir("orthonet_sqlite_test");
    path_ = (dir_ / "memory.db").string();
  }

  fs::path dir_;
  std::string path_;
};

TEST_F(SqliteStoreTest, RawCloudIsStoredForReencoding) {
  {
    auto db = SqliteStore::Open(path_, {});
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

TEST_F(SqliteStoreTest, RefusesAForeignSqliteFileAndLeavesItUntouched) {
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &raw), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(raw, "CREATE TABLE accounts(id INTEGER); INSERT INTO accounts VALUES (1);",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(raw);
  const auto before = fs::last_write_time(path_);
  const auto size = fs::file_size(path_);
  auto db = SqliteStore::Open(path_, {});
  EXPECT_EQ(db.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(db.status().message(), ::testing::HasSubstr("not an orthonet memory"));
  EXPECT_EQ(fs::last_write_time(path_), before);
  EXPECT_EQ(fs::file_size(path_), size);
  EXPECT_FALSE(fs::exists(path_ + "-wal"));
}

TEST_F(SqliteStoreTest, RefusesAFileThatIsNotSqlite) {
  { std::ofstream(path_) << std::string(4096, 'x'); }
  auto db = SqliteStore::Open(path_, {});
  EXPECT_EQ(db.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(db.status().message(), ::testing::HasSubstr("not a usable SQLite database"));
  EXPECT_EQ(fs::file_size(path_), 4096u);
}

TEST_F(SqliteStoreTest, RefusesANewerSchema) {
  { ASSERT_TRUE(SqliteStore::Open(path_, {}).ok()); }
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &raw), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(raw, "UPDATE orthonet_schema SET version = 99", nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(raw);
  auto db = SqliteStore::Open(path_, {});
  EXPECT_EQ(db.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(db.status().message(), ::testing::HasSubstr("newer"));
}

// A memory of schema 1 (before the classifier) keeps its views and gains the classifier tables.
TEST_F(SqliteStoreTest, MigratesASchemaOneMemory) {
  {
    auto db = SqliteStore::Open(path_, {});
    ASSERT_TRUE(db.ok());
    std::vector<NewView> views{View(0.1f), View(0.2f)};
    ASSERT_TRUE((*db)->InsertViews("mug", ViewSource::kTeach, "enc/1", views, "", "").ok());
  }
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &raw), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(raw,
                         "DROP TABLE classifier; DROP TABLE classifier_outputs; "
                         "DROP TABLE changes; ALTER TABLE requests DROP COLUMN version; "
                         "ALTER TABLE views DROP COLUMN object_name; "
                         "UPDATE orthonet_schema SET version = 1",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(raw);
  auto db = SqliteStore::Open(path_, {});
  ASSERT_TRUE(db.ok()) << db.status().ToString();
  EXPECT_EQ((*db)->schema_version(), MemoryStore::kSchemaVersion);
  EXPECT_EQ(*(*db)->CountViews(), 2u);
  auto head = (*db)->LoadClassifier();
  ASSERT_TRUE(head.ok()) << head.status().ToString();
  EXPECT_FALSE(head->has_value());
  // The change log starts empty; the views from before it are in the snapshot of version 0.
  EXPECT_EQ(*(*db)->MemoryVersion(), 0u);
  auto r = (*db)->InsertViews("mug", ViewSource::kTeach, "enc/1", std::vector{View(0.3f)}, "", "");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->version, 1u);
}

TEST_F(SqliteStoreTest, ReadOnlyRefusesAnEmptyFile) {
  StoreOptions options;
  options.read_only = true;
  // An empty SQLite file is not a memory to serve.
  { std::ofstream(path_).flush(); }
  auto empty = SqliteStore::Open(path_, options);
  EXPECT_EQ(empty.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(empty.status().message(), ::testing::HasSubstr("is empty"));
  EXPECT_EQ(fs::file_size(path_), 0u);
}

}  // namespace
}  // namespace orthonet
