#include "sql_dialect.h"

#include <cstring>

namespace orthonet::sql {

Params& Params::Int(std::int64_t v) {
  values_.emplace_back(v);
  return *this;
}

Params& Params::Text(std::string_view v) {
  values_.emplace_back(std::string(v));
  return *this;
}

Params& Params::Blob(const void* data, std::size_t bytes) {
  values_.emplace_back(Bytes(static_cast<const std::byte*>(data), bytes));
  return *this;
}

std::int64_t Rows::Int(int row, int col) const {
  const Cell& c = At(row, col);
  if (const auto* v = std::get_if<std::int64_t>(&c)) return *v;
  return 0;
}

std::string Rows::Text(int row, int col) const {
  const Cell& c = At(row, col);
  if (const auto* v = std::get_if<std::string>(&c)) return *v;
  if (const auto* v = std::get_if<std::int64_t>(&c)) return std::to_string(*v);
  return {};
}

std::vector<float> Rows::Floats(int row, int col) const {
  const auto* v = std::get_if<std::string>(&At(row, col));
  if (v == nullptr) return {};
  std::vector<float> out(v->size() / sizeof(float));
  if (!out.empty()) std::memcpy(out.data(), v->data(), out.size() * sizeof(float));
  return out;
}

std::vector<std::uint8_t> Rows::Bytes(int row, int col) const {
  const auto* v = std::get_if<std::string>(&At(row, col));
  if (v == nullptr) return {};
  return std::vector<std::uint8_t>(v->begin(), v->end());
}

Status Transaction::Begin(TransactionKind kind) {
  Status s = d_.Begin(kind);
  open_ = s.ok();
  return s;
}

Status Transaction::Commit() {
  Status s = d_.Commit();
  // A commit that failed may have left the transaction open (SQLite when busy): roll it back.
  open_ = !s.ok();
  return s;
}

}  // namespace orthonet::sql
