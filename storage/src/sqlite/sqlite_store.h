// SqliteStore: the learned memory in one SQLite file, in WAL mode with synchronous=FULL (a
// commit is fsynced before the call returns). The memory's rules are SqlMemoryStore's; this
// backend opens the file (and refuses one that is not a memory), polls for other processes'
// changes, and backs up with VACUUM INTO. Several processes may share the file on one host
// (never over a network file system). Private to storage/: everyone else sees MemoryStore.
#pragma once

#include "../sql/sql_memory_store.h"

struct sqlite3;

namespace orthonet {

class SqliteStore final : public SqlMemoryStore {
 public:
  // See OpenMemoryStore.
  static StatusOr<std::unique_ptr<SqliteStore>> Open(const std::string& path,
                                                     const StoreOptions& options);

  bool immutable() const override { return immutable_; }
  // Looks at MemoryVersion every StoreOptions::change_poll_interval.
  StatusOr<bool> WaitForChange(std::uint64_t version,
                               std::chrono::milliseconds timeout) const override;
  // VACUUM INTO on a separate read connection (WAL readers do not block the writer).
  StatusOr<std::uint64_t> Backup(const std::string& destination) const override;
  // The file plus its write-ahead log.
  std::uint64_t StorageBytes() const override;

 private:
  SqliteStore(std::string path, std::string open_name, sqlite3* db, bool read_only);
  // One SQLite connection to `name` (the path, or a file: URI for it) with this class's settings.
  static StatusOr<std::unique_ptr<SqliteStore>> Connect(const std::string& path,
                                                        const std::string& name, int flags,
                                                        bool read_only,
                                                        const StoreOptions& options);
  static StatusOr<std::unique_ptr<SqliteStore>> OpenReadOnly(const std::string& path,
                                                             const StoreOptions& options);

  // What sqlite3_open_v2 was given: the path, or a file: URI for it (read-only mode).
  std::string open_name_;
  // The dialect's connection, for opening checks (the dialect owns it).
  sqlite3* db_;
  bool immutable_ = false;
  std::chrono::milliseconds poll_{100};
};

}  // namespace orthonet
