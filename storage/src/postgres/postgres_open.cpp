#include <iterator>

#include "orthonet/core/status_macros.h"
#include "postgres_store.h"

// Opening a PostgreSQL memory: connect, identify the database, create or migrate the schema under
// the fleet's write lock (several daemons may start at once on a new database).
namespace orthonet {
namespace {

// The same schema versions as the SQLite backend (sqlite_schema.cpp), in PostgreSQL's types;
// entry i upgrades version i to i + 1. Integers are BIGINT, so every one reads back as 8 bytes.
constexpr const char* kMigrations[] = {
    R"sql(
CREATE TABLE orthonet_schema(version BIGINT NOT NULL);
CREATE TABLE categories(
  id BIGSERIAL PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  created_at BIGINT NOT NULL,
  updated_at BIGINT NOT NULL);
-- A sequence never hands out an id twice: an id a client holds never names another view.
CREATE TABLE views(
  id BIGSERIAL PRIMARY KEY,
  category_id BIGINT NOT NULL REFERENCES categories(id) ON DELETE CASCADE,
  source TEXT NOT NULL CHECK (source IN ('teach', 'correct')),
  encoder TEXT NOT NULL,
  descriptor BYTEA NOT NULL,
  cloud_xyz BYTEA NOT NULL,
  cloud_rgb BYTEA,
  frame_id TEXT NOT NULL DEFAULT '',
  n_points BIGINT NOT NULL,
  client TEXT NOT NULL DEFAULT '',
  request_id TEXT,
  created_at BIGINT NOT NULL);
CREATE INDEX views_by_category ON views(category_id);
CREATE TABLE requests(
  request_id TEXT PRIMARY KEY,
  category TEXT NOT NULL,
  created BIGINT NOT NULL,
  view_ids TEXT NOT NULL,
  category_views BIGINT NOT NULL,
  created_at BIGINT NOT NULL);
INSERT INTO orthonet_schema(version) VALUES (0);
)sql",
    R"sql(
CREATE TABLE classifier(
  id BIGINT PRIMARY KEY CHECK (id = 1),
  encoder TEXT NOT NULL,
  views BIGINT NOT NULL,
  last_view_id BIGINT NOT NULL,
  weights BYTEA NOT NULL,
  report TEXT NOT NULL DEFAULT '',
  trained_at BIGINT NOT NULL);
CREATE TABLE classifier_outputs(
  output BIGINT PRIMARY KEY,
  category TEXT NOT NULL);
)sql",
    R"sql(
CREATE TABLE changes(
  seq BIGINT PRIMARY KEY,
  kind TEXT NOT NULL,
  category TEXT NOT NULL DEFAULT '',
  target TEXT NOT NULL DEFAULT '',
  view_ids TEXT NOT NULL DEFAULT '',
  created_at BIGINT NOT NULL);
ALTER TABLE requests ADD COLUMN version BIGINT NOT NULL DEFAULT 0;
)sql",
};
static_assert(std::size(kMigrations) == MemoryStore::kSchemaVersion);

// Session settings, after every (re)connection: a commit returns once it is durable (and, with a
// synchronous standby configured on the server, once the standby has it too).
Status SessionSettings(pg::Connection& c, bool read_only) {
  std::string sql = "SET synchronous_commit = on; SET client_min_messages = warning;";
  if (read_only) sql += " SET default_transaction_read_only = on;";
  return c.ExecScript(sql.c_str(), "session settings");
}

// The stored schema version; -1 when the database holds no orthonet schema.
StatusOr<std::int64_t> StoredVersion(pg::Connection& c, const std::string& shown) {
  ORTHONET_ASSIGN_OR_RETURN(pg::Result t,
                            c.Exec("SELECT count(*) FROM information_schema.tables "
                                   "WHERE table_schema = current_schema() AND table_name = "
                                   "'orthonet_schema'"));
  if (t.Int(0, 0) == 0) {
    ORTHONET_ASSIGN_OR_RETURN(pg::Result n, c.Exec("SELECT count(*) FROM information_schema.tables "
                                                   "WHERE table_schema = current_schema()"));
    if (n.Int(0, 0) > 0) {
      return FailedPrecondition(shown + " holds " + std::to_string(n.Int(0, 0)) +
                                " tables but no orthonet memory; give orthonet a database (or "
                                "schema) of its own. Nothing was changed");
    }
    return -1;
  }
  ORTHONET_ASSIGN_OR_RETURN(pg::Result v, c.Exec("SELECT version FROM orthonet_schema"));
  if (v.rows() != 1) return FailedPrecondition(shown + ": schema version row missing");
  const std::int64_t version = v.Int(0, 0);
  if (version > MemoryStore::kSchemaVersion) {
    return FailedPrecondition(shown + " has schema version " + std::to_string(version) +
                              ", newer than this orthonetd understands (" +
                              std::to_string(MemoryStore::kSchemaVersion) + "); upgrade orthonetd");
  }
  return version;
}

}  // namespace

StatusOr<std::unique_ptr<PostgresStore>> PostgresStore::Open(const std::string& uri,
                                                             const StoreOptions& options) {
  const std::string shown = RedactedLocation(uri);
  ORTHONET_ASSIGN_OR_RETURN(std::unique_ptr<pg::Connection> c, pg::Connection::Open(uri, shown));
  const bool read_only = options.read_only;
  ORTHONET_RETURN_IF_ERROR(SessionSettings(*c, read_only));
  c->set_on_connect([read_only](pg::Connection& conn) { return SessionSettings(conn, read_only); });
  std::unique_ptr<PostgresStore> db(new PostgresStore(uri, shown, std::move(c), read_only));
  pg::Connection& conn = *db->c_;
  if (read_only) {
    ORTHONET_ASSIGN_OR_RETURN(const std::int64_t version, StoredVersion(conn, shown));
    if (version < 0) {
      return FailedPrecondition("read_only: the orthonet memory in " + shown +
                                " does not exist (the database has no orthonet tables); a "
                                "read-only memory must have been taught before");
    }
    if (version != kSchemaVersion) {
      return FailedPrecondition(shown + " has schema version " + std::to_string(version) +
                                " and this orthonetd uses " + std::to_string(kSchemaVersion) +
                                "; a read-only memory is never migrated: open it once without "
                                "read_only (or use a matching orthonetd)");
    }
    return db;
  }
  pg::Transaction tx(conn);
  ORTHONET_RETURN_IF_ERROR(db->BeginWrite(tx));
  ORTHONET_ASSIGN_OR_RETURN(std::int64_t version, StoredVersion(conn, shown));
  if (version < 0 && !options.create) {
    return FailedPrecondition(shown + " holds no orthonet memory and create is off");
  }
  for (std::int64_t v = version < 0 ? 0 : version; v < kSchemaVersion; ++v) {
    ORTHONET_RETURN_IF_ERROR(conn.ExecScript(kMigrations[v], "schema migration"));
  }
  if (version < kSchemaVersion) {
    ORTHONET_RETURN_IF_ERROR(
        conn.Exec("UPDATE orthonet_schema SET version = $1", pg::Params().Int(kSchemaVersion))
            .status());
  }
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return db;
}

Status PostgresStore::BeginWrite(pg::Transaction& tx) {
  ORTHONET_RETURN_IF_ERROR(tx.Begin());
  return c_->Exec("SELECT pg_advisory_xact_lock($1)", pg::Params().Int(kWriteLock)).status();
}

Status PostgresStore::CheckWritable() const {
  if (!read_only_) return Status::Ok();
  return FailedPrecondition(
      "this memory is read-only (orthonetd runs with read_only = true on " + shown_ +
      "): it recognises but does not learn; restart orthonetd without read_only to teach, "
      "correct or change it");
}

}  // namespace orthonet
