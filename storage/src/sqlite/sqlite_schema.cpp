#include "sqlite_schema.h"

#include <iterator>

#include "orthonet/core/status_macros.h"
#include "orthonet/storage/memory_store.h"
#include "sqlite_files.h"
#include "sqlite_statement.h"

namespace orthonet::sqlite {
namespace {

// Schema migrations, applied in order; entry i upgrades version i to i + 1.
constexpr const char* kMigrations[] = {
    R"sql(
CREATE TABLE orthonet_schema(version INTEGER NOT NULL);
CREATE TABLE categories(
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  created_at INTEGER NOT NULL,
  updated_at INTEGER NOT NULL);
-- AUTOINCREMENT: a deleted view's id is never reused, so an id a client holds never names another view.
CREATE TABLE views(
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  category_id INTEGER NOT NULL REFERENCES categories(id) ON DELETE CASCADE,
  source TEXT NOT NULL CHECK (source IN ('teach', 'correct')),
  encoder TEXT NOT NULL,
  descriptor BLOB NOT NULL,
  cloud_xyz BLOB NOT NULL,
  cloud_rgb BLOB,
  frame_id TEXT NOT NULL DEFAULT '',
  n_points INTEGER NOT NULL,
  client TEXT NOT NULL DEFAULT '',
  request_id TEXT,
  created_at INTEGER NOT NULL);
CREATE INDEX views_by_category ON views(category_id);
-- Applied Teach/Correct request ids and their answers (retry safety).
CREATE TABLE requests(
  request_id TEXT PRIMARY KEY,
  category TEXT NOT NULL,
  created INTEGER NOT NULL,
  view_ids TEXT NOT NULL,
  category_views INTEGER NOT NULL,
  created_at INTEGER NOT NULL);
INSERT INTO orthonet_schema(version) VALUES (0);
)sql",
    // 2: the trained classifier head (at most one), and the category of each of its outputs (''
    // once that category was forgotten).
    R"sql(
CREATE TABLE classifier(
  id INTEGER PRIMARY KEY CHECK (id = 1),
  encoder TEXT NOT NULL,
  views INTEGER NOT NULL,
  last_view_id INTEGER NOT NULL,
  weights BLOB NOT NULL,
  report TEXT NOT NULL DEFAULT '',
  trained_at INTEGER NOT NULL);
CREATE TABLE classifier_outputs(
  output INTEGER PRIMARY KEY,
  category TEXT NOT NULL);
)sql",
    // 3: the change log (MemoryStore): one row per committed write, seq = the memory version it
    // created; a request id remembers the version of its write.
    R"sql(
CREATE TABLE changes(
  seq INTEGER PRIMARY KEY,
  kind TEXT NOT NULL,
  category TEXT NOT NULL DEFAULT '',
  target TEXT NOT NULL DEFAULT '',
  view_ids TEXT NOT NULL DEFAULT '',
  created_at INTEGER NOT NULL);
ALTER TABLE requests ADD COLUMN version INTEGER NOT NULL DEFAULT 0;
)sql",
};
constexpr int kSchemaVersion = MemoryStore::kSchemaVersion;
static_assert(std::size(kMigrations) == kSchemaVersion);

}  // namespace

Status Identify(sqlite3* db, const std::string& path, bool read_only) {
  Stmt q(db, "SELECT count(*) FROM sqlite_master");
  if (!q.prepared() || q.Step() != SQLITE_ROW) {
    const int code = sqlite3_errcode(db);
    if (!read_only && (code == SQLITE_READONLY || code == SQLITE_CANTOPEN) &&
        !FolderWritable(path)) {
      return FailedPrecondition(
          NotWritable(path, std::string("SQLite cannot create its files beside it (") +
                                sqlite3_errmsg(db) + "); the folder is read-only for this user"));
    }
    return FailedPrecondition(path + " is not a usable SQLite database (" + sqlite3_errmsg(db) +
                              "); the file was left untouched");
  }
  const std::int64_t objects = q.Int(0);
  Stmt a(db, "PRAGMA application_id");
  a.Step();
  const std::int64_t app = a.Int(0);
  if (objects > 0 && app != kApplicationId) {
    return FailedPrecondition(path +
                              " is an SQLite database but not an orthonet memory "
                              "(application_id " +
                              std::to_string(app) + "); the file was left untouched");
  }
  if (read_only && objects == 0) {
    return FailedPrecondition("read_only: " + path +
                              " is empty, not an orthonet memory; a read-only memory must have "
                              "been taught before");
  }
  return Status::Ok();
}

StatusOr<int> StoredSchemaVersion(sqlite3* db, const std::string& path) {
  int version = 0;
  Stmt t(db, "SELECT count(*) FROM sqlite_master WHERE type='table' AND name='orthonet_schema'");
  t.Step();
  if (t.Int(0) > 0) {
    Stmt v(db, "SELECT version FROM orthonet_schema");
    if (v.Step() != SQLITE_ROW) return FailedPrecondition(path + ": schema version row missing");
    version = static_cast<int>(v.Int(0));
  }
  if (version > kSchemaVersion) {
    return FailedPrecondition(path + " has schema version " + std::to_string(version) +
                              ", newer than this orthonetd understands (" +
                              std::to_string(kSchemaVersion) + "); upgrade orthonetd");
  }
  return version;
}

Status CheckSchema(sqlite3* db, const std::string& path) {
  ORTHONET_ASSIGN_OR_RETURN(const int version, StoredSchemaVersion(db, path));
  if (version != kSchemaVersion) {
    return FailedPrecondition(path + " has schema version " + std::to_string(version) +
                              " and this orthonetd uses " + std::to_string(kSchemaVersion) +
                              "; a read-only memory is never migrated: open it once without "
                              "read_only (or use a matching orthonetd)");
  }
  return Status::Ok();
}

Status Migrate(sqlite3* db, const std::string& path) {
  Transaction tx(db);
  ORTHONET_RETURN_IF_ERROR(tx.Begin());
  ORTHONET_ASSIGN_OR_RETURN(const int version, StoredSchemaVersion(db, path));
  for (int v = version; v < kSchemaVersion; ++v) {
    ORTHONET_RETURN_IF_ERROR(Exec(db, kMigrations[v], "schema migration"));
  }
  if (version < kSchemaVersion) {
    Stmt u(db, "UPDATE orthonet_schema SET version = ?");
    if (u.Bind(1, std::int64_t{kSchemaVersion}).Step() != SQLITE_DONE) {
      return u.Error("schema version update");
    }
    const std::string pragma = "PRAGMA application_id=" + std::to_string(kApplicationId);
    ORTHONET_RETURN_IF_ERROR(Exec(db, pragma.c_str(), "application id"));
  }
  return tx.Commit();
}

}  // namespace orthonet::sqlite
