#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "../sql/sql_schema.h"
#include "orthonet/core/status_macros.h"
#include "sqlite_dialect.h"
#include "sqlite_files.h"
#include "sqlite_schema.h"
#include "sqlite_statement.h"
#include "sqlite_store.h"

// Opening an SQLite memory: writable (created, identified, put in WAL mode, migrated) or
// read-only (never written, never migrated; read as immutable when its folder is not writable).
namespace orthonet {

StatusOr<std::unique_ptr<SqliteStore>> SqliteStore::Open(const std::string& path,
                                                         const StoreOptions& options) {
  if (options.read_only) return OpenReadOnly(path, options);
  const int flags =
      SQLITE_OPEN_READWRITE | (options.create ? SQLITE_OPEN_CREATE : 0) | SQLITE_OPEN_FULLMUTEX;
  ORTHONET_ASSIGN_OR_RETURN(std::unique_ptr<SqliteStore> db,
                            Connect(path, path, flags, false, options));
  sqlite3* raw = db->db_;
  // SQLite silently opens a file it may not write read-only; a daemon that cannot learn must
  // say so at start-up, not at the first Teach.
  if (sqlite3_db_readonly(raw, "main") == 1) {
    return FailedPrecondition(sqlite::NotWritable(path, "the file is read-only for this user"));
  }
  ORTHONET_RETURN_IF_ERROR(sqlite::Identify(raw, path, false));
  if (Status s = sqlite::Exec(raw, "PRAGMA journal_mode=WAL", "cannot enable WAL"); !s.ok()) {
    // A file in rollback mode (copied, restored) needs to create its -wal beside it.
    const int code = sqlite3_errcode(raw);
    if ((code == SQLITE_READONLY || code == SQLITE_CANTOPEN) && !sqlite::FolderWritable(path)) {
      return FailedPrecondition(
          sqlite::NotWritable(path, "SQLite cannot create its files beside it (" + s.message() +
                                        "); the folder is read-only for this user"));
    }
    return s;
  }
  // FULL: the WAL is fsynced at every commit, so an acknowledged write survives power loss.
  ORTHONET_RETURN_IF_ERROR(
      sqlite::Exec(raw, "PRAGMA synchronous=FULL; PRAGMA foreign_keys=ON", "pragmas"));
  {
    std::lock_guard lock(db->mutex());
    sql::Transaction tx(db->dialect());
    ORTHONET_RETURN_IF_ERROR(tx.Begin(sql::TransactionKind::kWrite));
    ORTHONET_ASSIGN_OR_RETURN(const int version, sqlite::StoredSchemaVersion(raw, path));
    ORTHONET_RETURN_IF_ERROR(sql::Migrate(db->dialect(), version));
    ORTHONET_RETURN_IF_ERROR(tx.Commit());
  }
  return db;
}

StatusOr<std::unique_ptr<SqliteStore>> SqliteStore::OpenReadOnly(const std::string& path,
                                                                 const StoreOptions& options) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    return FailedPrecondition("read_only: " + path + " does not exist (" + std::strerror(errno) +
                              "); a read-only memory must have been taught before");
  }
  // An interrupted write in rollback mode: only a writer may roll it back, and an immutable
  // reader would ignore the journal and read the half-written pages.
  if (sqlite::FileSize(path + "-journal") > 0) {
    return FailedPrecondition(path + "-journal holds an interrupted write: open " + path +
                              " once without read_only so that SQLite rolls it back; the file "
                              "was left untouched");
  }
  // A WAL database is read through its -shm index, which SQLite creates beside the file (and
  // leaves there: a read-only connection cannot remove it). In a folder this process may not
  // write, the file can only be read as immutable (no locks, no -wal), which is exact only when
  // no -wal file holds commits that are not in the main file yet and nobody changes the file.
  const int flags = SQLITE_OPEN_READONLY | SQLITE_OPEN_URI | SQLITE_OPEN_FULLMUTEX;
  for (const char* query : {"mode=ro", "mode=ro&immutable=1"}) {
    const bool immutable = std::strstr(query, "immutable") != nullptr;
    if (immutable && sqlite::FileSize(path + "-wal") > 0) {
      return FailedPrecondition(
          path + "-wal holds commits that are not in " + path +
          " yet, and this process cannot create " + path +
          "-shm to read them (the folder is read-only for uid " + std::to_string(::geteuid()) +
          "): stop every writer of the file cleanly (that merges the log), or make the folder "
          "writable; the file was left untouched");
    }
    StatusOr<std::unique_ptr<SqliteStore>> connected =
        Connect(path, sqlite::FileUri(path, query), flags, true, options);
    if (!connected.ok()) return connected.status();
    std::unique_ptr<SqliteStore> db = std::move(connected).value();
    Status s = sqlite::Identify(db->db_, path, true);
    const int code = sqlite3_errcode(db->db_);
    if (!s.ok() && !immutable && (code == SQLITE_READONLY || code == SQLITE_CANTOPEN) &&
        !sqlite::FolderWritable(path)) {
      continue;
    }
    if (!s.ok()) return s;
    db->immutable_ = immutable;
    ORTHONET_ASSIGN_OR_RETURN(const int version, sqlite::StoredSchemaVersion(db->db_, path));
    ORTHONET_RETURN_IF_ERROR(sql::CheckReadOnlySchema(path, version));
    return db;
  }
  return Internal("unreachable");
}

StatusOr<std::unique_ptr<SqliteStore>> SqliteStore::Connect(const std::string& path,
                                                            const std::string& name, int flags,
                                                            bool read_only,
                                                            const StoreOptions& options) {
  sqlite3* raw = nullptr;
  if (sqlite3_open_v2(name.c_str(), &raw, flags, nullptr) != SQLITE_OK) {
    std::string msg = raw ? sqlite3_errmsg(raw) : "out of memory";
    sqlite3_close(raw);
    return FailedPrecondition("cannot open database " + path + (read_only ? " read-only: " : ": ") +
                              msg);
  }
  // Owned by the store's dialect from here on, closed with it.
  std::unique_ptr<SqliteStore> db(new SqliteStore(path, name, raw, read_only));
  db->poll_ = std::max(options.change_poll_interval, std::chrono::milliseconds(1));
  sqlite3_busy_timeout(raw, options.busy_timeout_ms);
  sqlite3_extended_result_codes(raw, 0);
  return db;
}

SqliteStore::SqliteStore(std::string path, std::string open_name, sqlite3* db, bool read_only)
    : SqlMemoryStore(std::make_unique<sqlite::Dialect>(db), std::move(path), read_only),
      open_name_(std::move(open_name)),
      db_(db) {}

}  // namespace orthonet
