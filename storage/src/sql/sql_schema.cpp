#include "sql_schema.h"

#include <iterator>

#include "orthonet/core/status_macros.h"
#include "orthonet/storage/memory_store.h"

namespace orthonet::sql {
namespace {

// Schema migrations, applied in order; entry i upgrades version i to i + 1. {integer}, {blob},
// {rowid} and {serial} are the dialect's type names (SchemaTypes).
constexpr const char* kMigrations[] = {
    R"sql(
CREATE TABLE orthonet_schema(version {integer} NOT NULL);
CREATE TABLE categories(
  id {rowid},
  name TEXT NOT NULL UNIQUE,
  created_at {integer} NOT NULL,
  updated_at {integer} NOT NULL);
-- {serial}: a deleted view's id is never handed out again, so an id a client holds never names
-- another view.
CREATE TABLE views(
  id {serial},
  category_id {integer} NOT NULL REFERENCES categories(id) ON DELETE CASCADE,
  source TEXT NOT NULL CHECK (source IN ('teach', 'correct')),
  encoder TEXT NOT NULL,
  descriptor {blob} NOT NULL,
  cloud_xyz {blob} NOT NULL,
  cloud_rgb {blob},
  frame_id TEXT NOT NULL DEFAULT '',
  n_points {integer} NOT NULL,
  client TEXT NOT NULL DEFAULT '',
  request_id TEXT,
  created_at {integer} NOT NULL);
CREATE INDEX views_by_category ON views(category_id);
-- Applied Teach/Correct request ids and their answers (retry safety).
CREATE TABLE requests(
  request_id TEXT PRIMARY KEY,
  category TEXT NOT NULL,
  created {integer} NOT NULL,
  view_ids TEXT NOT NULL,
  category_views {integer} NOT NULL,
  created_at {integer} NOT NULL);
INSERT INTO orthonet_schema(version) VALUES (0);
)sql",
    // 2: the trained classifier head (at most one), and the category of each of its outputs (''
    // once that category was forgotten).
    R"sql(
CREATE TABLE classifier(
  id {integer} PRIMARY KEY CHECK (id = 1),
  encoder TEXT NOT NULL,
  views {integer} NOT NULL,
  last_view_id {integer} NOT NULL,
  weights {blob} NOT NULL,
  report TEXT NOT NULL DEFAULT '',
  trained_at {integer} NOT NULL);
CREATE TABLE classifier_outputs(
  output {integer} PRIMARY KEY,
  category TEXT NOT NULL);
)sql",
    // 3: the change log (MemoryStore): one row per committed write, seq = the memory version it
    // created; a request id remembers the version of its write.
    R"sql(
CREATE TABLE changes(
  seq {integer} PRIMARY KEY,
  kind TEXT NOT NULL,
  category TEXT NOT NULL DEFAULT '',
  target TEXT NOT NULL DEFAULT '',
  view_ids TEXT NOT NULL DEFAULT '',
  created_at {integer} NOT NULL);
ALTER TABLE requests ADD COLUMN version {integer} NOT NULL DEFAULT 0;
)sql",
    // 4: the object a view shows (NewView::object; '' for the views stored before: each its own).
    R"sql(
ALTER TABLE views ADD COLUMN object_name TEXT NOT NULL DEFAULT '';
)sql",
};
constexpr int kSchemaVersion = MemoryStore::kSchemaVersion;
static_assert(std::size(kMigrations) == kSchemaVersion);

std::string InTypes(std::string sql, const SchemaTypes& types) {
  for (const auto& [token, name] :
       {std::pair{"{integer}", &types.integer}, std::pair{"{blob}", &types.blob},
        std::pair{"{rowid}", &types.rowid}, std::pair{"{serial}", &types.serial}}) {
    const std::string t = token;
    for (std::size_t at = sql.find(t); at != std::string::npos; at = sql.find(t, at)) {
      sql.replace(at, t.size(), *name);
      at += name->size();
    }
  }
  return sql;
}

}  // namespace

Status Migrate(Dialect& d, std::int64_t version) {
  if (version >= kSchemaVersion) return Status::Ok();
  for (std::int64_t v = version; v < kSchemaVersion; ++v) {
    ORTHONET_RETURN_IF_ERROR(d.Script(InTypes(kMigrations[v], d.types()), "schema migration"));
  }
  ORTHONET_RETURN_IF_ERROR(d.Run("UPDATE orthonet_schema SET version = ?",
                                 Params().Int(kSchemaVersion), "schema version update")
                               .status());
  return d.SchemaMigrated();
}

Status CheckNotNewer(const std::string& shown, std::int64_t version) {
  if (version <= kSchemaVersion) return Status::Ok();
  return FailedPrecondition(shown + " has schema version " + std::to_string(version) +
                            ", newer than this orthonetd understands (" +
                            std::to_string(kSchemaVersion) + "); upgrade orthonetd");
}

Status CheckReadOnlySchema(const std::string& shown, std::int64_t version) {
  ORTHONET_RETURN_IF_ERROR(CheckNotNewer(shown, version));
  if (version == kSchemaVersion) return Status::Ok();
  return FailedPrecondition(shown + " has schema version " + std::to_string(version) +
                            " and this orthonetd uses " + std::to_string(kSchemaVersion) +
                            "; a read-only memory is never migrated: open it once without "
                            "read_only (or use a matching orthonetd)");
}

}  // namespace orthonet::sql
