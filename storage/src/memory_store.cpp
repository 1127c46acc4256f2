#include "orthonet/storage/memory_store.h"

#include "postgres/postgres_store.h"
#include "sqlite/sqlite_store.h"

namespace orthonet {

const char* ViewSourceName(ViewSource source) {
  return source == ViewSource::kTeach ? "teach" : "correct";
}

bool IsPostgresLocation(std::string_view location) {
  return location.starts_with("postgresql://") || location.starts_with("postgres://");
}

std::string RedactedLocation(std::string_view location) {
  if (!IsPostgresLocation(location)) return std::string(location);
  // scheme://user:password@host...: the password is between the first ':' after the scheme and
  // the '@' that ends the user part.
  const std::size_t start = location.find("://") + 3;
  const std::size_t at = location.find('@', start);
  const std::size_t slash = location.find('/', start);
  std::string out(location);
  if (at != std::string_view::npos && (slash == std::string_view::npos || at < slash)) {
    const std::size_t colon = location.find(':', start);
    if (colon != std::string_view::npos && colon < at) {
      out = std::string(location.substr(0, colon)) + ":***" + std::string(location.substr(at));
    }
  }
  // A password given as a parameter (?password=...) goes too.
  if (std::size_t p = out.find("password="); p != std::string::npos) {
    const std::size_t end = out.find('&', p);
    out = out.substr(0, p) + "password=***" + (end == std::string::npos ? "" : out.substr(end));
  }
  return out;
}

StatusOr<std::unique_ptr<MemoryStore>> OpenMemoryStore(const std::string& location,
                                                       const StoreOptions& options) {
  if (IsPostgresLocation(location)) {
    StatusOr<std::unique_ptr<PostgresStore>> pg = PostgresStore::Open(location, options);
    if (!pg.ok()) return pg.status();
    return std::unique_ptr<MemoryStore>(std::move(pg).value());
  }
  StatusOr<std::unique_ptr<SqliteStore>> sqlite = SqliteStore::Open(location, options);
  if (!sqlite.ok()) return sqlite.status();
  return std::unique_ptr<MemoryStore>(std::move(sqlite).value());
}

}  // namespace orthonet
