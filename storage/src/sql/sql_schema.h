// The memory's schema, one list of versions for every backend: the migrations that build it
// version by version (written once, in each database's type names), and the rules on a stored
// version that is newer than this build or, read-only, not the one it writes. How a backend
// finds a database's version (and tells a foreign one) stays with the backend. Private to
// storage/.
#pragma once

#include <cstdint>
#include <string>

#include "orthonet/core/status.h"
#include "sql_dialect.h"

namespace orthonet::sql {

// Brings a memory of schema `version` (0: none yet) to MemoryStore::kSchemaVersion, inside the
// write transaction the caller holds; nothing to do when it is there already.
Status Migrate(Dialect& d, std::int64_t version);
// FAILED_PRECONDITION when `version` is newer than this build understands.
Status CheckNotNewer(const std::string& shown, std::int64_t version);
// A read-only memory is never migrated: its schema must be the one this build writes.
Status CheckReadOnlySchema(const std::string& shown, std::int64_t version);

}  // namespace orthonet::sql
