// What the SQL backends do differently, and nothing else: run one statement with its parameters
// and hand back its rows, transactions, the mapping of the database's errors onto statuses, and
// the few steps only one database needs. SqlMemoryStore writes the memory's rules once over it.
// Statements use `?` placeholders and the SQL both SQLite and PostgreSQL accept. Private to
// storage/.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "orthonet/core/status.h"

namespace orthonet::sql {

// A statement's parameters, in the order of its `?`s. Integers and text are copied; a blob is
// referenced, so the bytes must outlive the statement's run (they are a view's descriptor or
// cloud, too large to copy).
class Params {
 public:
  using Bytes = std::span<const std::byte>;
  using Value = std::variant<std::int64_t, std::string, Bytes>;

  Params& Int(std::int64_t v);
  // An id, count or version: stored as SQL's signed 64-bit integer, as Rows::Count reads it.
  Params& Unsigned(std::uint64_t v) { return Int(static_cast<std::int64_t>(v)); }
  Params& Text(std::string_view v);
  Params& Blob(const void* data, std::size_t bytes);
  template <typename T>
  Params& Blob(const std::vector<T>& v) {
    return Blob(v.data(), v.size() * sizeof(T));
  }
  const std::vector<Value>& values() const { return values_; }

 private:
  std::vector<Value> values_;
};

// The rows a statement returned (with RETURNING, a write's too) and how many rows it changed.
// A NULL reads as 0 or as empty.
class Rows {
 public:
  using Cell = std::variant<std::monostate, std::int64_t, std::string>;

  explicit Rows(int columns = 0) : columns_(columns) {}
  int size() const { return columns_ == 0 ? 0 : static_cast<int>(cells_.size()) / columns_; }
  bool empty() const { return size() == 0; }
  std::uint64_t changed() const { return changed_; }

  std::int64_t Int(int row, int col) const;
  std::uint64_t Count(int row, int col) const { return static_cast<std::uint64_t>(Int(row, col)); }
  // Text, or a blob's bytes.
  std::string Text(int row, int col) const;
  std::vector<float> Floats(int row, int col) const;
  std::vector<std::uint8_t> Bytes(int row, int col) const;

  // For the dialects: cells are appended row by row.
  void AppendNull() { cells_.emplace_back(std::in_place_index<0>); }
  void AppendInt(std::int64_t v) { cells_.emplace_back(std::in_place_index<1>, v); }
  void AppendBytes(const void* data, std::size_t bytes) {
    cells_.emplace_back(std::in_place_index<2>, static_cast<const char*>(data), bytes);
  }
  void set_changed(std::uint64_t n) { changed_ = n; }

 private:
  const Cell& At(int row, int col) const {
    return cells_[static_cast<std::size_t>(row * columns_ + col)];
  }
  int columns_;
  std::vector<Cell> cells_;
  std::uint64_t changed_ = 0;
};

// One row of a statement's result, read in place (no copy of the row first): what the large
// scans use. A NULL reads as 0 or as empty.
class Row {
 public:
  virtual ~Row() = default;
  virtual std::int64_t Int(int col) const = 0;
  std::uint64_t Count(int col) const { return static_cast<std::uint64_t>(Int(col)); }
  virtual std::string Text(int col) const = 0;
  virtual std::vector<float> Floats(int col) const = 0;
  virtual std::vector<std::uint8_t> Bytes(int col) const = 0;
};

enum class TransactionKind {
  kWrite,     // one writer at a time across every process sharing the memory
  kSnapshot,  // reads that all see one instant, never blocking a writer
};

// The type names the one schema (sql_schema.cpp) is written in.
struct SchemaTypes {
  std::string integer;  // 64-bit
  std::string blob;
  std::string rowid;   // an integer key the database hands out
  std::string serial;  // the same, never handed out twice even after a delete
};

class Dialect {
 public:
  virtual ~Dialect() = default;

  // Runs one statement. A failure says `what` was not done and maps the database's error the
  // one way its backend does (busy or unreachable: UNAVAILABLE; disk full: RESOURCE_EXHAUSTED).
  virtual StatusOr<Rows> Run(std::string_view sql, const Params& params, std::string_view what) = 0;
  // Runs one query and hands each of its rows to `fn` as it is read, stopping at its first
  // error; returns how many rows there were.
  virtual StatusOr<std::size_t> Each(std::string_view sql, const Params& params,
                                     std::string_view what,
                                     const std::function<Status(const Row&)>& fn) = 0;
  // Several statements without parameters or results (schema migrations).
  virtual Status Script(std::string_view sql, std::string_view what) = 0;

  // A Begin that fails leaves no transaction open.
  virtual Status Begin(TransactionKind kind) = 0;
  virtual Status Commit() = 0;
  // Ends the open transaction, if any, undoing what it wrote.
  virtual void Rollback() = 0;

  // Inside a write's transaction, once the change it made is in the log (PostgreSQL notifies
  // the other processes; they hear of it at the commit).
  virtual Status ChangeAppended(std::uint64_t seq) = 0;
  // Inside an import's transaction, after rows were written with their ids given (PostgreSQL
  // moves its id sequences past them).
  virtual Status IdsImported() = 0;
  // Inside a migration's transaction (SQLite marks the file as an orthonet memory).
  virtual Status SchemaMigrated() = 0;
  virtual const SchemaTypes& types() const = 0;
};

// Begins in the constructor's Begin call and rolls back in the destructor unless committed.
class Transaction {
 public:
  explicit Transaction(Dialect& d) : d_(d) {}
  ~Transaction() {
    if (open_) d_.Rollback();
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  Status Begin(TransactionKind kind);
  Status Commit();

 private:
  Dialect& d_;
  bool open_ = false;
};

}  // namespace orthonet::sql
