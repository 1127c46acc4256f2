// The SQLite C API in the shapes the store uses: a prepared statement that finalises itself, a
// write transaction that rolls back unless committed, and the one mapping of SQLite's errors
// onto statuses. Private to storage/.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "orthonet/core/status.h"

namespace orthonet::sqlite {

// The connection's last error as a status a caller can act on: BUSY/LOCKED and I/O errors are
// UNAVAILABLE (retry later; an I/O error says the disk may be full or failing), FULL is
// RESOURCE_EXHAUSTED, READONLY is FAILED_PRECONDITION, anything else INTERNAL.
Status ErrorStatus(sqlite3* db, std::string_view what);

// sqlite3_exec of statements without results; a failure through ErrorStatus.
Status Exec(sqlite3* db, const char* sql, std::string_view what);

class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql);
  ~Stmt();
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  bool prepared() const { return rc_ == SQLITE_OK; }
  Stmt& Bind(int i, std::int64_t v);
  Stmt& Bind(int i, std::string_view v);
  Stmt& BindBlob(int i, const void* data, std::size_t bytes);
  void Reset();
  // SQLITE_ROW or SQLITE_DONE on success.
  int Step() { return rc_ = sqlite3_step(stmt_); }
  std::int64_t Int(int col) const { return sqlite3_column_int64(stmt_, col); }
  std::string Text(int col) const;
  std::vector<float> Floats(int col) const;
  std::vector<std::uint8_t> Bytes(int col) const;
  // A read that failed: INTERNAL with SQLite's message.
  Status Error(std::string_view what) const;

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  int rc_;
};

// BEGIN ... COMMIT around reads that must see one snapshot (WAL readers never block the writer);
// ends in the destructor.
class ReadTransaction {
 public:
  explicit ReadTransaction(sqlite3* db) : db_(db) {}
  ~ReadTransaction();
  ReadTransaction(const ReadTransaction&) = delete;
  ReadTransaction& operator=(const ReadTransaction&) = delete;
  Status Begin();

 private:
  sqlite3* db_;
  bool open_ = false;
};

// BEGIN IMMEDIATE ... COMMIT; rolls back in the destructor unless committed.
class Transaction {
 public:
  explicit Transaction(sqlite3* db) : db_(db) {}
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  Status Begin();
  Status Commit();

 private:
  sqlite3* db_;
  bool done_ = false;
};

}  // namespace orthonet::sqlite
