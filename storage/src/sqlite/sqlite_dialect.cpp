#include "sqlite_dialect.h"

#include <sqlite3.h>

#include <cstring>
#include <memory>

#include "sqlite_schema.h"
#include "sqlite_statement.h"

namespace orthonet::sqlite {

Dialect::~Dialect() { sqlite3_close_v2(db_); }

namespace {

using Statement = std::unique_ptr<sqlite3_stmt, int (*)(sqlite3_stmt*)>;

// A statement prepared with its parameters bound (the values stay Params'), ready to step.
StatusOr<Statement> Prepare(sqlite3* db, std::string_view sql, const sql::Params& params,
                            std::string_view what) {
  sqlite3_stmt* raw = nullptr;
  if (sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &raw, nullptr) !=
      SQLITE_OK) {
    return ErrorStatus(db, what);
  }
  Statement stmt(raw, &sqlite3_finalize);
  int i = 1;
  for (const sql::Params::Value& v : params.values()) {
    if (const auto* n = std::get_if<std::int64_t>(&v)) {
      sqlite3_bind_int64(raw, i, *n);
    } else if (const auto* t = std::get_if<std::string>(&v)) {
      sqlite3_bind_text(raw, i, t->data(), static_cast<int>(t->size()), SQLITE_STATIC);
    } else {
      const auto& b = std::get<sql::Params::Bytes>(v);
      // A zero-length blob must still be a blob, not NULL.
      sqlite3_bind_blob64(raw, i, b.empty() ? static_cast<const void*>("") : b.data(), b.size(),
                          SQLITE_STATIC);
    }
    ++i;
  }
  return stmt;
}

// The statement's current row.
class CurrentRow final : public sql::Row {
 public:
  explicit CurrentRow(sqlite3_stmt* stmt) : stmt_(stmt) {}
  std::int64_t Int(int col) const override { return sqlite3_column_int64(stmt_, col); }
  std::string Text(int col) const override {
    const void* p = sqlite3_column_blob(stmt_, col);
    return p ? std::string(static_cast<const char*>(p), Size(col)) : std::string();
  }
  std::vector<float> Floats(int col) const override {
    std::vector<float> v(Size(col) / sizeof(float));
    if (!v.empty()) std::memcpy(v.data(), sqlite3_column_blob(stmt_, col), v.size() * 4);
    return v;
  }
  std::vector<std::uint8_t> Bytes(int col) const override {
    const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, col));
    return p ? std::vector<std::uint8_t>(p, p + Size(col)) : std::vector<std::uint8_t>{};
  }

 private:
  std::size_t Size(int col) const {
    return static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col));
  }
  sqlite3_stmt* stmt_;
};

}  // namespace

StatusOr<sql::Rows> Dialect::Run(std::string_view sql, const sql::Params& params,
                                 std::string_view what) {
  StatusOr<Statement> prepared = Prepare(db_, sql, params, what);
  if (!prepared.ok()) return prepared.status();
  sqlite3_stmt* raw = prepared->get();
  const int columns = sqlite3_column_count(raw);
  sql::Rows rows(columns);
  int rc;
  while ((rc = sqlite3_step(raw)) == SQLITE_ROW) {
    for (int c = 0; c < columns; ++c) {
      switch (sqlite3_column_type(raw, c)) {
        case SQLITE_NULL:
          rows.AppendNull();
          break;
        case SQLITE_INTEGER:
          rows.AppendInt(sqlite3_column_int64(raw, c));
          break;
        default: {
          // Text and blobs alike as bytes (a float column is never read).
          const void* p = sqlite3_column_blob(raw, c);
          const int bytes = sqlite3_column_bytes(raw, c);
          rows.AppendBytes(p ? p : "", p ? static_cast<std::size_t>(bytes) : 0);
        }
      }
    }
  }
  if (rc != SQLITE_DONE) return ErrorStatus(db_, what);
  rows.set_changed(static_cast<std::uint64_t>(sqlite3_changes(db_)));
  return rows;
}

StatusOr<std::size_t> Dialect::Each(std::string_view sql, const sql::Params& params,
                                    std::string_view what,
                                    const std::function<Status(const sql::Row&)>& fn) {
  StatusOr<Statement> prepared = Prepare(db_, sql, params, what);
  if (!prepared.ok()) return prepared.status();
  const CurrentRow row(prepared->get());
  std::size_t n = 0;
  int rc;
  while ((rc = sqlite3_step(prepared->get())) == SQLITE_ROW) {
    if (Status s = fn(row); !s.ok()) return s;
    ++n;
  }
  if (rc != SQLITE_DONE) return ErrorStatus(db_, what);
  return n;
}

Status Dialect::Script(std::string_view sql, std::string_view what) {
  return Exec(db_, std::string(sql).c_str(), what);
}

Status Dialect::Begin(sql::TransactionKind kind) {
  return kind == sql::TransactionKind::kWrite
             ? Exec(db_, "BEGIN IMMEDIATE", "cannot start a write transaction")
             : Exec(db_, "BEGIN", "cannot start a read");
}

Status Dialect::Commit() { return Exec(db_, "COMMIT", "cannot commit"); }

void Dialect::Rollback() {
  if (sqlite3_get_autocommit(db_) == 0) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
}

Status Dialect::SchemaMigrated() {
  const std::string pragma = "PRAGMA application_id=" + std::to_string(kApplicationId);
  return Exec(db_, pragma.c_str(), "application id");
}

const sql::SchemaTypes& Dialect::types() const {
  static const sql::SchemaTypes kTypes{.integer = "INTEGER",
                                       .blob = "BLOB",
                                       .rowid = "INTEGER PRIMARY KEY",
                                       .serial = "INTEGER PRIMARY KEY AUTOINCREMENT"};
  return kTypes;
}

}  // namespace orthonet::sqlite
