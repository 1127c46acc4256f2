// SQLite as SqlMemoryStore's dialect: statements prepared and stepped on one connection, which it
// owns; BEGIN IMMEDIATE for writes (one writer at a time across processes), a plain BEGIN for
// snapshots (WAL readers never block the writer); errors mapped by sqlite::ErrorStatus. Private
// to storage/.
#pragma once

#include "../sql/sql_dialect.h"

struct sqlite3;

namespace orthonet::sqlite {

class Dialect final : public sql::Dialect {
 public:
  explicit Dialect(sqlite3* db) : db_(db) {}
  ~Dialect() override;
  Dialect(const Dialect&) = delete;
  Dialect& operator=(const Dialect&) = delete;

  StatusOr<sql::Rows> Run(std::string_view sql, const sql::Params& params,
                          std::string_view what) override;
  StatusOr<std::size_t> Each(std::string_view sql, const sql::Params& params, std::string_view what,
                             const std::function<Status(const sql::Row&)>& fn) override;
  Status Script(std::string_view sql, std::string_view what) override;
  Status Begin(sql::TransactionKind kind) override;
  Status Commit() override;
  void Rollback() override;
  Status ChangeAppended(std::uint64_t) override { return Status::Ok(); }
  // AUTOINCREMENT follows explicit ids by itself.
  Status IdsImported() override { return Status::Ok(); }
  // PRAGMA application_id: the file is an orthonet memory.
  Status SchemaMigrated() override;
  const sql::SchemaTypes& types() const override;

 private:
  sqlite3* db_;
};

}  // namespace orthonet::sqlite
