// PostgreSQL as SqlMemoryStore's dialect, on one libpq connection it owns: `?` placeholders
// become $1, $2, ...; writes hold the fleet's advisory lock for their transaction, so the change
// log is gapless and in commit order; snapshots are REPEATABLE READ; each change is NOTIFYed on
// `orthonet_changes` at its commit; errors are mapped by pg::Connection. Private to storage/.
#pragma once

#include <memory>

#include "../sql/sql_dialect.h"
#include "pg_connection.h"

namespace orthonet::pg {

// The channel every write notifies, which WaitForChange listens to.
inline constexpr const char* kChangeChannel = "orthonet_changes";

class Dialect final : public sql::Dialect {
 public:
  // The advisory lock key every orthonet write holds ("orthonet" in ASCII).
  static constexpr std::int64_t kWriteLock = 0x6f7274686f6e6574;

  explicit Dialect(std::unique_ptr<Connection> c) : c_(std::move(c)) {}

  StatusOr<sql::Rows> Run(std::string_view sql, const sql::Params& params,
                          std::string_view what) override;
  StatusOr<std::size_t> Each(std::string_view sql, const sql::Params& params, std::string_view what,
                             const std::function<Status(const sql::Row&)>& fn) override;
  Status Script(std::string_view sql, std::string_view what) override;
  Status Begin(sql::TransactionKind kind) override;
  Status Commit() override;
  void Rollback() override;
  Status ChangeAppended(std::uint64_t seq) override;
  // Explicit ids do not move the sequences: new views and categories continue after the copy.
  Status IdsImported() override;
  Status SchemaMigrated() override { return Status::Ok(); }
  const sql::SchemaTypes& types() const override;

  Connection& connection() { return *c_; }

 private:
  // Runs the statement, checking that the store can read each column's type.
  StatusOr<Result> Exec(std::string_view sql, const sql::Params& params, std::string_view what);
  std::unique_ptr<Connection> c_;
};

}  // namespace orthonet::pg
