#include "pg_connection.h"

#include <cstdlib>
#include <cstring>

namespace orthonet::pg {

std::int64_t Result::Int(int row, int col) const {
  const auto* p = reinterpret_cast<const unsigned char*>(PQgetvalue(r_.get(), row, col));
  const int n = PQgetlength(r_.get(), row, col);
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v = (v << 8) | p[i];
  // Sign-extend the narrower integer types.
  if (n > 0 && n < 8 && (p[0] & 0x80)) v |= ~std::uint64_t{0} << (8 * n);
  return static_cast<std::int64_t>(v);
}

std::uint64_t Result::changed() const {
  const char* n = r_ ? PQcmdTuples(r_.get()) : "";
  return std::strtoull(n, nullptr, 10);
}

std::string Result::Text(int row, int col) const {
  return std::string(PQgetvalue(r_.get(), row, col),
                     static_cast<std::size_t>(PQgetlength(r_.get(), row, col)));
}

std::vector<float> Result::Floats(int row, int col) const {
  const int n = PQgetlength(r_.get(), row, col);
  std::vector<float> out(static_cast<std::size_t>(n) / sizeof(float));
  if (!out.empty()) std::memcpy(out.data(), PQgetvalue(r_.get(), row, col), out.size() * 4);
  return out;
}

std::vector<std::uint8_t> Result::Bytes(int row, int col) const {
  const auto* p = reinterpret_cast<const std::uint8_t*>(PQgetvalue(r_.get(), row, col));
  return std::vector<std::uint8_t>(p, p + PQgetlength(r_.get(), row, col));
}

void Params::Push(std::string value, int format) {
  values_.push_back(std::make_unique<std::string>(std::move(value)));
  pointers_.push_back(values_.back()->data());
  lengths_.push_back(static_cast<int>(values_.back()->size()));
  formats_.push_back(format);
}

Params& Params::Int(std::int64_t v) {
  Push(std::to_string(v), 0);
  return *this;
}

Params& Params::Text(std::string_view v) {
  Push(std::string(v), 0);
  return *this;
}

Params& Params::Blob(const void* data, std::size_t bytes) {
  Push(std::string(static_cast<const char*>(data), bytes), 1);
  return *this;
}

std::string UnreachableMessage(const std::string& shown, std::string_view detail) {
  std::string d(detail);
  while (!d.empty() && (d.back() == '\n' || d.back() == ' ')) d.pop_back();
  return "PostgreSQL at " + shown + " is unreachable (" + d +
         "); recognition goes on from the memory in RAM, and writes work again by themselves "
         "once the server is back";
}

StatusOr<std::unique_ptr<Connection>> Connection::Open(const std::string& conninfo,
                                                       const std::string& shown) {
  // connect_timeout before dbname: a value in the URI itself overrides it. Writes fail fast
  // while the server is down instead of hanging for the TCP timeout.
  const char* keys[] = {"connect_timeout", "fallback_application_name", "dbname", nullptr};
  const char* values[] = {"3", "orthonetd", conninfo.c_str(), nullptr};
  PGconn* conn = PQconnectdbParams(keys, values, /*expand_dbname=*/1);
  if (conn == nullptr) return Internal("out of memory connecting to PostgreSQL");
  if (PQstatus(conn) != CONNECTION_OK) {
    std::string msg = PQerrorMessage(conn);
    PQfinish(conn);
    return Unavailable(UnreachableMessage(shown, msg));
  }
  return std::unique_ptr<Connection>(new Connection(conn, shown));
}

Connection::~Connection() { PQfinish(conn_); }

Status Connection::EnsureConnected() {
  if (PQstatus(conn_) == CONNECTION_OK) return Status::Ok();
  in_transaction_ = false;
  PQreset(conn_);
  if (PQstatus(conn_) != CONNECTION_OK) {
    return Unavailable(UnreachableMessage(shown_, PQerrorMessage(conn_)));
  }
  if (on_connect_) return on_connect_(*this);
  return Status::Ok();
}

Status Connection::ErrorStatus(const PGresult* r, std::string_view what) const {
  const char* state = r ? PQresultErrorField(r, PG_DIAG_SQLSTATE) : nullptr;
  const std::string code = state ? state : "";
  std::string msg = r ? PQresultErrorMessage(r) : PQerrorMessage(conn_);
  if (msg.empty()) msg = PQerrorMessage(conn_);
  while (!msg.empty() && msg.back() == '\n') msg.pop_back();
  const std::string text = std::string(what) + ": " + msg;
  // Lost connection, server shutting down or starting, a standby that cannot write: the
  // server is not there for writes right now.
  if (PQstatus(conn_) != CONNECTION_OK || code.starts_with("08") || code == "57P01" ||
      code == "57P02" || code == "57P03") {
    return Unavailable(std::string(what) + ": " + UnreachableMessage(shown_, msg));
  }
  if (code == "25006") {
    return Unavailable(text + " (" + shown_ +
                       " is a read-only standby; point database at the primary)");
  }
  if (code == "40001" || code == "40P01") return Unavailable(text + " (retry the request)");
  if (code == "53100") return ResourceExhausted(text + " (the PostgreSQL server's disk is full)");
  if (code.starts_with("53")) return ResourceExhausted(text);
  if (code == "42501") return FailedPrecondition(text + " (grant the user the rights it needs)");
  return Internal(text);
}

StatusOr<Result> Connection::Exec(const char* sql, const Params& params, std::string_view what) {
  if (!in_transaction_) {
    if (Status s = EnsureConnected(); !s.ok()) return s;
  }
  PGresult* r = PQexecParams(conn_, sql, params.size(), nullptr, params.values(), params.lengths(),
                             params.formats(), /*resultFormat=*/1);
  ExecStatusType st = r ? PQresultStatus(r) : PGRES_FATAL_ERROR;
  // A connection the server closed (it restarted) is only found broken by using it. Outside a
  // transaction nothing was done yet (a read, or the BEGIN of a write): reconnect and run it
  // again, so that the first call after an outage does not fail for nothing.
  if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK && !in_transaction_ &&
      PQstatus(conn_) == CONNECTION_BAD) {
    PQclear(r);
    if (Status s = EnsureConnected(); !s.ok()) return s;
    r = PQexecParams(conn_, sql, params.size(), nullptr, params.values(), params.lengths(),
                     params.formats(), /*resultFormat=*/1);
    st = r ? PQresultStatus(r) : PGRES_FATAL_ERROR;
  }
  if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK) {
    Status s = ErrorStatus(r, what);
    PQclear(r);
    return s;
  }
  return Result(r);
}

Status Connection::ExecScript(const char* sql, std::string_view what) {
  PGresult* r = PQexec(conn_, sql);
  const ExecStatusType st = r ? PQresultStatus(r) : PGRES_FATAL_ERROR;
  Status s = st == PGRES_COMMAND_OK || st == PGRES_TUPLES_OK ? Status::Ok() : ErrorStatus(r, what);
  PQclear(r);
  return s;
}

}  // namespace orthonet::pg
