// The SQLite C API in the shapes the backend uses outside its dialect (opening, identifying and
// backing up a file): a prepared statement that finalises itself, and the one mapping of
// SQLite's errors onto statuses, which the dialect uses too. Private to storage/.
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

}  // namespace orthonet::sqlite
