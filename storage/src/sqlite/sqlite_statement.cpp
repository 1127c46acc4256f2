#include "sqlite_statement.h"

#include <cstring>

namespace orthonet::sqlite {
namespace {

// A write the disk refused (full, failing, or a file size limit): nothing of the request was
// committed, and a retry may succeed once an operator made room.
constexpr const char* kIoErrorHint =
    " (the disk may be full or failing; nothing of this request was stored)";

}  // namespace

Status ErrorStatus(sqlite3* db, std::string_view what) {
  const int code = sqlite3_errcode(db);
  std::string msg = std::string(what) + ": " + sqlite3_errmsg(db);
  if (code == SQLITE_FULL) return ResourceExhausted(msg);
  if (code == SQLITE_READONLY) return FailedPrecondition(msg);
  if (code == SQLITE_BUSY || code == SQLITE_LOCKED) return Unavailable(msg);
  if ((code & 0xff) == SQLITE_IOERR) return Unavailable(msg + kIoErrorHint);
  return Internal(msg);
}

Status Exec(sqlite3* db, const char* sql, std::string_view what) {
  if (sqlite3_exec(db, sql, nullptr, nullptr, nullptr) != SQLITE_OK) return ErrorStatus(db, what);
  return Status::Ok();
}

Stmt::Stmt(sqlite3* db, const char* sql) : db_(db) {
  rc_ = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr);
}

Stmt::~Stmt() { sqlite3_finalize(stmt_); }

Stmt& Stmt::Bind(int i, std::int64_t v) {
  sqlite3_bind_int64(stmt_, i, v);
  return *this;
}

Stmt& Stmt::Bind(int i, std::string_view v) {
  sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  return *this;
}

Stmt& Stmt::BindBlob(int i, const void* data, std::size_t bytes) {
  // A zero-length blob must still be a blob, not NULL.
  sqlite3_bind_blob64(stmt_, i, bytes ? data : "", bytes, SQLITE_TRANSIENT);
  return *this;
}

void Stmt::Reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

std::string Stmt::Text(int col) const {
  const auto* t = sqlite3_column_text(stmt_, col);
  return t ? std::string(reinterpret_cast<const char*>(t),
                         static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col)))
           : std::string();
}

std::vector<float> Stmt::Floats(int col) const {
  const int bytes = sqlite3_column_bytes(stmt_, col);
  std::vector<float> v(static_cast<std::size_t>(bytes) / sizeof(float));
  if (!v.empty()) std::memcpy(v.data(), sqlite3_column_blob(stmt_, col), v.size() * sizeof(float));
  return v;
}

std::vector<std::uint8_t> Stmt::Bytes(int col) const {
  const int bytes = sqlite3_column_bytes(stmt_, col);
  const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, col));
  return p ? std::vector<std::uint8_t>(p, p + bytes) : std::vector<std::uint8_t>{};
}

Status Stmt::Error(std::string_view what) const {
  return Internal(std::string(what) + ": " + sqlite3_errmsg(db_));
}

}  // namespace orthonet::sqlite
