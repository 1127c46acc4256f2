#include "../sql/sql_schema.h"
#include "orthonet/core/status_macros.h"
#include "postgres_dialect.h"
#include "postgres_store.h"

// Opening a PostgreSQL memory: connect, identify the database, create or migrate the schema under
// the fleet's write lock (several daemons may start at once on a new database).
namespace orthonet {
namespace {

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
  ORTHONET_RETURN_IF_ERROR(sql::CheckNotNewer(shown, version));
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
  pg::Connection& conn = *c;
  std::unique_ptr<PostgresStore> db(
      new PostgresStore(uri, shown, std::make_unique<pg::Dialect>(std::move(c)), read_only));
  if (read_only) {
    ORTHONET_ASSIGN_OR_RETURN(const std::int64_t version, StoredVersion(conn, shown));
    if (version < 0) {
      return FailedPrecondition("read_only: the orthonet memory in " + shown +
                                " does not exist (the database has no orthonet tables); a "
                                "read-only memory must have been taught before");
    }
    ORTHONET_RETURN_IF_ERROR(sql::CheckReadOnlySchema(shown, version));
    return db;
  }
  // Under the fleet's write lock: several daemons may start at once on a new database.
  sql::Transaction tx(db->dialect());
  ORTHONET_RETURN_IF_ERROR(tx.Begin(sql::TransactionKind::kWrite));
  ORTHONET_ASSIGN_OR_RETURN(const std::int64_t version, StoredVersion(conn, shown));
  if (version < 0 && !options.create) {
    return FailedPrecondition(shown + " holds no orthonet memory and create is off");
  }
  ORTHONET_RETURN_IF_ERROR(sql::Migrate(db->dialect(), version < 0 ? 0 : version));
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return db;
}

}  // namespace orthonet
