// libpq in the shapes the PostgreSQL backend uses: a connection that reconnects when it finds
// itself broken, statements with parameters and binary results, and the one mapping of
// PostgreSQL's errors onto statuses. Private to storage/.
#pragma once

#include <libpq-fe.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "orthonet/core/status.h"

namespace orthonet::pg {

// Owns a PGresult; values are read in binary format (the store asks for binary results).
class Result {
 public:
  Result() = default;
  explicit Result(PGresult* r) : r_(r, &PQclear) {}
  int rows() const { return r_ ? PQntuples(r_.get()) : 0; }
  int columns() const { return r_ ? PQnfields(r_.get()) : 0; }
  Oid type(int col) const { return PQftype(r_.get(), col); }
  // Rows an INSERT, UPDATE or DELETE changed.
  std::uint64_t changed() const;
  bool IsNull(int row, int col) const { return PQgetisnull(r_.get(), row, col) != 0; }
  // A big-endian integer of 1, 2, 4 or 8 bytes (the column's binary form).
  std::int64_t Int(int row, int col) const;
  std::string Text(int row, int col) const;
  const char* Value(int row, int col) const { return PQgetvalue(r_.get(), row, col); }
  std::size_t Length(int row, int col) const {
    return static_cast<std::size_t>(PQgetlength(r_.get(), row, col));
  }
  std::vector<float> Floats(int row, int col) const;
  std::vector<std::uint8_t> Bytes(int row, int col) const;

 private:
  std::shared_ptr<PGresult> r_;
};

// A statement's parameters: integers and text as text, blobs as binary.
class Params {
 public:
  Params& Int(std::int64_t v);
  Params& Text(std::string_view v);
  Params& Blob(const void* data, std::size_t bytes);
  int size() const { return static_cast<int>(values_.size()); }
  const char* const* values() const { return pointers_.data(); }
  const int* lengths() const { return lengths_.data(); }
  const int* formats() const { return formats_.data(); }

 private:
  void Push(std::string value, int format);
  std::vector<std::unique_ptr<std::string>> values_;  // stable addresses
  std::vector<const char*> pointers_;
  std::vector<int> lengths_;
  std::vector<int> formats_;
};

class Connection {
 public:
  // `conninfo`: a libpq URI; `shown`: the same without its password, for messages.
  // UNAVAILABLE when the server cannot be reached.
  static StatusOr<std::unique_ptr<Connection>> Open(const std::string& conninfo,
                                                    const std::string& shown);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Runs one statement (binary results). Outside a transaction a broken connection is reset
  // first, and a statement that found it broken runs once more after a reset; a failure maps
  // through the rules in ErrorStatus, its message starting with `what`.
  StatusOr<Result> Exec(const char* sql, const Params& params = {},
                        std::string_view what = "PostgreSQL");
  // Several statements without parameters or results (schema migrations).
  Status ExecScript(const char* sql, std::string_view what);
  PGconn* raw() { return conn_; }
  const std::string& shown() const { return shown_; }
  bool in_transaction() const { return in_transaction_; }
  void set_in_transaction(bool v) { in_transaction_ = v; }
  // Reconnects if the connection is broken; UNAVAILABLE when that fails.
  Status EnsureConnected();
  // A hook run after every (re)connection: session settings.
  void set_on_connect(std::function<Status(Connection&)> hook) { on_connect_ = std::move(hook); }

 private:
  Connection(PGconn* conn, std::string shown) : conn_(conn), shown_(std::move(shown)) {}
  Status ErrorStatus(const PGresult* r, std::string_view what) const;

  PGconn* conn_;
  std::string shown_;
  bool in_transaction_ = false;
  std::function<Status(Connection&)> on_connect_;
};

// The message every "PostgreSQL is down" status carries.
std::string UnreachableMessage(const std::string& shown, std::string_view detail);

}  // namespace orthonet::pg
