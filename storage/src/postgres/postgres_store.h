// PostgresStore: the learned memory in a PostgreSQL database, shared by every orthonetd of a
// fleet. The memory's rules are SqlMemoryStore's; this backend opens the database (creating or
// migrating the schema under the fleet's write lock), waits for other daemons' changes by
// LISTENing on a second connection, backs up into an SQLite file and reports the database's
// size. A commit returns after PostgreSQL made it durable (synchronous_commit = on, the
// session's setting). A lost connection is reset at the next call; while the server is away
// every call fails fast with UNAVAILABLE. Private to storage/: everyone else sees MemoryStore.
#pragma once

#include <mutex>

#include "../sql/sql_memory_store.h"
#include "pg_connection.h"

namespace orthonet {
namespace pg {
class Dialect;
}

class PostgresStore final : public SqlMemoryStore {
 public:
  // See OpenMemoryStore.
  static StatusOr<std::unique_ptr<PostgresStore>> Open(const std::string& uri,
                                                       const StoreOptions& options);

  bool immutable() const override { return false; }
  StatusOr<bool> WaitForChange(std::uint64_t version,
                               std::chrono::milliseconds timeout) const override;
  // An SQLite file, through CopyMemory.
  StatusOr<std::uint64_t> Backup(const std::string& destination) const override;
  // pg_database_size of the memory's database.
  std::uint64_t StorageBytes() const override;

 private:
  PostgresStore(std::string uri, std::string shown, std::unique_ptr<pg::Dialect> dialect,
                bool read_only);

  std::string uri_;
  pg::Dialect* pg_;  // the dialect SqlMemoryStore owns
  // WaitForChange's own connection, LISTENing (opened at its first call).
  mutable std::mutex listen_mu_;
  mutable std::unique_ptr<pg::Connection> listener_;
};

}  // namespace orthonet
