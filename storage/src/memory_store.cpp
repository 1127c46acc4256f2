#include "orthonet/storage/memory_store.h"

#include "sqlite/sqlite_store.h"

namespace orthonet {

const char* ViewSourceName(ViewSource source) {
  return source == ViewSource::kTeach ? "teach" : "correct";
}

StatusOr<std::unique_ptr<MemoryStore>> OpenMemoryStore(const std::string& location,
                                                       const StoreOptions& options) {
  StatusOr<std::unique_ptr<SqliteStore>> sqlite = SqliteStore::Open(location, options);
  if (!sqlite.ok()) return sqlite.status();
  return std::unique_ptr<MemoryStore>(std::move(sqlite).value());
}

}  // namespace orthonet
