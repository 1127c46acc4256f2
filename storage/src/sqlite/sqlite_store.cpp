#include "sqlite_store.h"

#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <thread>

#include "orthonet/core/status_macros.h"
#include "sqlite_files.h"
#include "sqlite_statement.h"

// What only the SQLite backend does: poll for changes, back up, measure its files.
namespace orthonet {

StatusOr<bool> SqliteStore::WaitForChange(std::uint64_t version,
                                          std::chrono::milliseconds timeout) const {
  // SQLite has no notifications: look at the version (an index lookup) every poll interval.
  const auto end = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    ORTHONET_ASSIGN_OR_RETURN(const std::uint64_t now, MemoryVersion());
    if (now != version) return true;
    const auto left = end - std::chrono::steady_clock::now();
    if (left <= std::chrono::steady_clock::duration::zero()) return false;
    std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(left, poll_));
  }
}

StatusOr<std::uint64_t> SqliteStore::Backup(const std::string& destination) const {
  if (::access(destination.c_str(), F_OK) == 0) {
    return AlreadyExists(destination +
                         " exists already; choose a new name (backups never overwrite)");
  }
  sqlite3* reader = nullptr;
  // The way this connection was opened (an immutable read-only memory cannot be read otherwise).
  const int flags = SQLITE_OPEN_READONLY | (read_only() ? SQLITE_OPEN_URI : 0);
  if (sqlite3_open_v2(read_only() ? open_name_.c_str() : path().c_str(), &reader, flags, nullptr) !=
      SQLITE_OK) {
    std::string msg = reader ? sqlite3_errmsg(reader) : "out of memory";
    sqlite3_close(reader);
    return Internal("cannot open " + path() + " for the backup: " + msg);
  }
  sqlite3_busy_timeout(reader, 5000);
  Status result = Status::Ok();
  {
    sqlite::Stmt v(reader, "VACUUM INTO ?");
    if (!v.prepared()) {
      result = v.Error("cannot prepare the backup");
    } else if (v.Bind(1, destination).Step() != SQLITE_DONE) {
      const int code = sqlite3_errcode(reader);
      std::string msg = "backup to " + destination + " failed: " + sqlite3_errmsg(reader);
      result = code == SQLITE_FULL       ? ResourceExhausted(msg)
               : code == SQLITE_CANTOPEN ? FailedPrecondition(msg + " (is the folder writable?)")
                                         : Internal(msg);
    }
  }
  sqlite3_close_v2(reader);
  if (!result.ok()) {
    ::unlink(destination.c_str());
    return result;
  }
  return sqlite::FileSize(destination);
}

std::uint64_t SqliteStore::StorageBytes() const {
  return sqlite::FileSize(path()) + sqlite::FileSize(path() + "-wal");
}

}  // namespace orthonet
