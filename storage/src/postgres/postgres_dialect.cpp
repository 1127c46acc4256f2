#include "postgres_dialect.h"

#include "orthonet/core/status_macros.h"

namespace orthonet::pg {
namespace {

// The statement with its `?`s numbered as PostgreSQL wants them ($1, $2, ...); a `?` inside a
// quoted literal stays.
std::string Numbered(std::string_view sql) {
  std::string out;
  out.reserve(sql.size() + 16);
  int n = 0;
  bool quoted = false;
  for (char ch : sql) {
    if (ch == '\'') quoted = !quoted;
    if (ch == '?' && !quoted) {
      out += '$';
      out += std::to_string(++n);
    } else {
      out += ch;
    }
  }
  return out;
}

// Column types the store reads, by their OIDs (pg_type.h): integers are decoded, text and
// bytea kept as bytes.
enum : Oid { kBool = 16, kBytea = 17, kInt8 = 20, kInt2 = 21, kInt4 = 23, kText = 25 };

// Row `i` of a result.
class ResultRow final : public sql::Row {
 public:
  ResultRow(const Result& r, int i) : r_(r), i_(i) {}
  std::int64_t Int(int col) const override { return r_.IsNull(i_, col) ? 0 : r_.Int(i_, col); }
  std::string Text(int col) const override { return r_.Text(i_, col); }
  std::vector<float> Floats(int col) const override { return r_.Floats(i_, col); }
  std::vector<std::uint8_t> Bytes(int col) const override { return r_.Bytes(i_, col); }

 private:
  const Result& r_;
  int i_;
};

}  // namespace

StatusOr<Result> Dialect::Exec(std::string_view sql, const sql::Params& params,
                               std::string_view what) {
  Params p;
  for (const sql::Params::Value& v : params.values()) {
    if (const auto* n = std::get_if<std::int64_t>(&v)) {
      p.Int(*n);
    } else if (const auto* t = std::get_if<std::string>(&v)) {
      p.Text(*t);
    } else {
      const auto& b = std::get<sql::Params::Bytes>(v);
      p.Blob(b.data(), b.size());
    }
  }
  ORTHONET_ASSIGN_OR_RETURN(Result r, c_->Exec(Numbered(sql).c_str(), p, what));
  for (int c = 0; c < r.columns(); ++c) {
    const Oid type = r.type(c);
    if (type != kBool && type != kBytea && type != kInt8 && type != kInt2 && type != kInt4 &&
        type != kText) {
      return Internal(std::string(what) + ": column " + std::to_string(c) + " has type OID " +
                      std::to_string(type) + ", which the store does not read");
    }
  }
  return r;
}

StatusOr<sql::Rows> Dialect::Run(std::string_view sql, const sql::Params& params,
                                 std::string_view what) {
  ORTHONET_ASSIGN_OR_RETURN(Result r, Exec(sql, params, what));
  const int columns = r.columns();
  sql::Rows rows(columns);
  for (int i = 0; i < r.rows(); ++i) {
    for (int c = 0; c < columns; ++c) {
      if (r.IsNull(i, c)) {
        rows.AppendNull();
      } else if (r.type(c) == kBytea || r.type(c) == kText) {
        rows.AppendBytes(r.Value(i, c), r.Length(i, c));
      } else {
        rows.AppendInt(r.Int(i, c));
      }
    }
  }
  rows.set_changed(r.changed());
  return rows;
}

StatusOr<std::size_t> Dialect::Each(std::string_view sql, const sql::Params& params,
                                    std::string_view what,
                                    const std::function<Status(const sql::Row&)>& fn) {
  ORTHONET_ASSIGN_OR_RETURN(Result r, Exec(sql, params, what));
  for (int i = 0; i < r.rows(); ++i) {
    if (Status s = fn(ResultRow(r, i)); !s.ok()) return s;
  }
  return static_cast<std::size_t>(r.rows());
}

Status Dialect::Script(std::string_view sql, std::string_view what) {
  return c_->ExecScript(std::string(sql).c_str(), what);
}

Status Dialect::Begin(sql::TransactionKind kind) {
  ORTHONET_RETURN_IF_ERROR(c_->EnsureConnected());
  const bool write = kind == sql::TransactionKind::kWrite;
  ORTHONET_RETURN_IF_ERROR(
      c_->Exec(write ? "BEGIN" : "BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY", {},
               "cannot start a transaction")
          .status());
  c_->set_in_transaction(true);
  if (!write) return Status::Ok();
  Status locked = c_->Exec("SELECT pg_advisory_xact_lock($1)", Params().Int(kWriteLock),
                           "cannot take the memory's write lock")
                      .status();
  // A Begin that fails leaves no transaction open: the caller will not roll it back.
  if (!locked.ok()) Rollback();
  return locked;
}

Status Dialect::Commit() {
  StatusOr<Result> r = c_->Exec("COMMIT", {}, "cannot commit");
  // Over either way; when the connection broke during the commit its outcome is unknown, and a
  // retry with the same request id is answered from the first commit if there was one.
  c_->set_in_transaction(false);
  return r.status();
}

void Dialect::Rollback() {
  if (!c_->in_transaction()) return;
  PQclear(PQexec(c_->raw(), "ROLLBACK"));
  c_->set_in_transaction(false);
}

Status Dialect::ChangeAppended(std::uint64_t seq) {
  // Delivered to the listeners when the transaction commits, never before.
  return c_
      ->Exec("SELECT pg_notify($1, $2)", Params().Text(kChangeChannel).Text(std::to_string(seq)),
             "cannot notify the change")
      .status();
}

Status Dialect::IdsImported() {
  return c_->ExecScript(
      "SELECT setval(pg_get_serial_sequence('views', 'id'), "
      "greatest((SELECT max(id) FROM views), 1)); "
      "SELECT setval(pg_get_serial_sequence('categories', 'id'), "
      "greatest((SELECT max(id) FROM categories), 1))",
      "cannot move the id sequences");
}

const sql::SchemaTypes& Dialect::types() const {
  // Integers are BIGINT, so every one reads back as 8 bytes.
  static const sql::SchemaTypes kTypes{.integer = "BIGINT",
                                       .blob = "BYTEA",
                                       .rowid = "BIGSERIAL PRIMARY KEY",
                                       .serial = "BIGSERIAL PRIMARY KEY"};
  return kTypes;
}

}  // namespace orthonet::pg
