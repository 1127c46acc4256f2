#include "postgres_store.h"

#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "../sqlite/sqlite_files.h"
#include "orthonet/core/status_macros.h"
#include "orthonet/storage/memory_copy.h"
#include "postgres_dialect.h"

// What only the PostgreSQL backend does: wait for other daemons' changes, back up into SQLite,
// report the database's size.
namespace orthonet {
namespace {

using pg::Result;

std::uint64_t U(std::int64_t v) { return static_cast<std::uint64_t>(v); }

}  // namespace

PostgresStore::PostgresStore(std::string uri, std::string shown,
                             std::unique_ptr<pg::Dialect> dialect, bool read_only)
    : SqlMemoryStore(std::move(dialect), std::move(shown), read_only),
      uri_(std::move(uri)),
      pg_(static_cast<pg::Dialect*>(&this->dialect())) {}

StatusOr<bool> PostgresStore::WaitForChange(std::uint64_t version,
                                            std::chrono::milliseconds timeout) const {
  std::lock_guard lock(listen_mu_);
  const auto end = std::chrono::steady_clock::now() + timeout;
  bool fresh = false;
  if (!listener_ || PQstatus(listener_->raw()) != CONNECTION_OK) {
    listener_.reset();
    ORTHONET_ASSIGN_OR_RETURN(listener_, pg::Connection::Open(uri_, path()));
    ORTHONET_RETURN_IF_ERROR(listener_->ExecScript(
        (std::string("LISTEN ") + pg::kChangeChannel).c_str(), "cannot listen for changes"));
    fresh = true;
  }
  if (fresh) {
    // Changes committed before LISTEN took effect were never notified to this connection.
    ORTHONET_ASSIGN_OR_RETURN(Result v,
                              listener_->Exec("SELECT coalesce(max(seq), 0) FROM changes"));
    if (U(v.Int(0, 0)) != version) return true;
  }
  PGconn* conn = listener_->raw();
  for (;;) {
    if (PQconsumeInput(conn) == 0) {
      return Unavailable(pg::UnreachableMessage(path(), PQerrorMessage(conn)));
    }
    bool notified = false;
    while (PGnotify* n = PQnotifies(conn)) {
      notified = true;
      PQfreemem(n);
    }
    if (notified) return true;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        end - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      // No notification: look at the version anyway (one index lookup per wait), so that a
      // notification lost with a connection, or a LISTEN a reset dropped, costs one wait and
      // never leaves the follower behind.
      ORTHONET_ASSIGN_OR_RETURN(const std::uint64_t now, MemoryVersion());
      return now != version;
    }
    pollfd p{PQsocket(conn), POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) < 0 && errno != EINTR) {
      return Unavailable(pg::UnreachableMessage(path(), std::strerror(errno)));
    }
  }
}

StatusOr<std::uint64_t> PostgresStore::Backup(const std::string& destination) const {
  if (::access(destination.c_str(), F_OK) == 0) {
    return AlreadyExists(destination +
                         " exists already; choose a new name (backups never overwrite)");
  }
  StatusOr<std::unique_ptr<MemoryStore>> file = OpenMemoryStore(destination);
  if (!file.ok()) return file.status();
  StatusOr<MemoryDigest> copied = CopyMemory(*this, **file);
  file->reset();
  if (!copied.ok()) {
    for (const char* suffix : {"", "-wal", "-shm"}) ::unlink((destination + suffix).c_str());
    return copied.status();
  }
  return sqlite::FileSize(destination);
}

std::uint64_t PostgresStore::StorageBytes() const {
  std::lock_guard lock(mutex());
  StatusOr<Result> q = pg_->connection().Exec("SELECT pg_database_size(current_database())");
  return q.ok() ? U(q->Int(0, 0)) : 0;
}

}  // namespace orthonet
