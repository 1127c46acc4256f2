// How an SQLite file is told to be an orthonet memory, and its schema version read (the schema
// itself is sql_schema.cpp's, the same for every backend): the checks that refuse a file which
// is not an orthonet memory or comes from a newer orthonet. Private to storage/.
#pragma once

#include <sqlite3.h>

#include <string>

#include "orthonet/core/status.h"

namespace orthonet::sqlite {

// "ORTN": marks the file as an orthonet memory (PRAGMA application_id), so that a foreign SQLite
// file given by mistake is refused instead of being written into.
inline constexpr int kApplicationId = 0x4F52544E;

// Refuses a file that is not an orthonet memory (or, read-only, an empty one), before anything
// writes to it.
Status Identify(sqlite3* db, const std::string& path, bool read_only);
// The schema version the file holds (0 for a new file); refuses one newer than this build.
StatusOr<int> StoredSchemaVersion(sqlite3* db, const std::string& path);

}  // namespace orthonet::sqlite
