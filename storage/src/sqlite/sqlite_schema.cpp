#include "sqlite_schema.h"

#include "../sql/sql_schema.h"
#include "orthonet/core/status_macros.h"
#include "sqlite_files.h"
#include "sqlite_statement.h"

namespace orthonet::sqlite {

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
  ORTHONET_RETURN_IF_ERROR(sql::CheckNotNewer(path, version));
  return version;
}

}  // namespace orthonet::sqlite
