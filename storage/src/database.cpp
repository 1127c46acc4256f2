#include "orthonet/storage/database.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <sstream>

namespace orthonet {
namespace {

// "ORTN": marks the file as an orthonet memory (PRAGMA application_id), so that a foreign SQLite
// file given by mistake is refused instead of being written into.
constexpr int kApplicationId = 0x4F52544E;

// Schema migrations, applied in order; entry i upgrades version i to i + 1.
constexpr const char* kMigrations[] = {
    R"sql(
CREATE TABLE orthonet_schema(version INTEGER NOT NULL);
CREATE TABLE categories(
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  created_at INTEGER NOT NULL,
  updated_at INTEGER NOT NULL);
-- AUTOINCREMENT: a deleted view's id is never reused, so an id a client holds never names another view.
CREATE TABLE views(
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  category_id INTEGER NOT NULL REFERENCES categories(id) ON DELETE CASCADE,
  source TEXT NOT NULL CHECK (source IN ('teach', 'correct')),
  encoder TEXT NOT NULL,
  descriptor BLOB NOT NULL,
  cloud_xyz BLOB NOT NULL,
  cloud_rgb BLOB,
  frame_id TEXT NOT NULL DEFAULT '',
  n_points INTEGER NOT NULL,
  client TEXT NOT NULL DEFAULT '',
  request_id TEXT,
  created_at INTEGER NOT NULL);
CREATE INDEX views_by_category ON views(category_id);
-- Applied Teach/Correct request ids and their answers (retry safety).
CREATE TABLE requests(
  request_id TEXT PRIMARY KEY,
  category TEXT NOT NULL,
  created INTEGER NOT NULL,
  view_ids TEXT NOT NULL,
  category_views INTEGER NOT NULL,
  created_at INTEGER NOT NULL);
INSERT INTO orthonet_schema(version) VALUES (0);
)sql",
};
static_assert(std::size(kMigrations) == Database::kSchemaVersion);

// A prepared statement that finalises itself.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) {
    rc_ = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr);
  }
  ~Stmt() { sqlite3_finalize(stmt_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  bool prepared() const { return rc_ == SQLITE_OK; }
  Stmt& Bind(int i, std::int64_t v) {
    sqlite3_bind_int64(stmt_, i, v);
    return *this;
  }
  Stmt& Bind(int i, std::string_view v) {
    sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& BindBlob(int i, const void* data, std::size_t bytes) {
    // A zero-length blob must still be a blob, not NULL.
    sqlite3_bind_blob64(stmt_, i, bytes ? data : "", bytes, SQLITE_TRANSIENT);
    return *this;
  }
  void Reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
  // SQLITE_ROW or SQLITE_DONE on success.
  int Step() { return rc_ = sqlite3_step(stmt_); }
  std::int64_t Int(int col) const { return sqlite3_column_int64(stmt_, col); }
  std::string Text(int col) const {
    const auto* t = sqlite3_column_text(stmt_, col);
    return t ? std::string(reinterpret_cast<const char*>(t),
                           static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col)))
             : std::string();
  }
  std::vector<float> Floats(int col) const {
    const int bytes = sqlite3_column_bytes(stmt_, col);
    std::vector<float> v(static_cast<std::size_t>(bytes) / sizeof(float));
    if (!v.empty())
      std::memcpy(v.data(), sqlite3_column_blob(stmt_, col), v.size() * sizeof(float));
    return v;
  }
  std::vector<std::uint8_t> Bytes(int col) const {
    const int bytes = sqlite3_column_bytes(stmt_, col);
    const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, col));
    return p ? std::vector<std::uint8_t>(p, p + bytes) : std::vector<std::uint8_t>{};
  }
  Status Error(std::string_view what) const {
    return Internal(std::string(what) + ": " + sqlite3_errmsg(db_));
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  int rc_;
};

// A write the disk refused (full, failing, or a file size limit): nothing of the request was
// committed, and a retry may succeed once an operator made room.
constexpr const char* kIoErrorHint =
    " (the disk may be full or failing; nothing of this request was stored)";

Status Exec(sqlite3* db, const char* sql, std::string_view what) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = std::string(what) + ": " + (err ? err : sqlite3_errmsg(db));
    sqlite3_free(err);
    const int code = sqlite3_errcode(db);
    if (code == SQLITE_BUSY || code == SQLITE_LOCKED) return Unavailable(msg);
    if (code == SQLITE_FULL) return ResourceExhausted(msg);
    if (code == SQLITE_READONLY) return FailedPrecondition(msg);
    if ((code & 0xff) == SQLITE_IOERR) return Unavailable(msg + kIoErrorHint);
    return Internal(msg);
  }
  return Status::Ok();
}

// Rolls back unless committed.
class Transaction {
 public:
  explicit Transaction(sqlite3* db) : db_(db) {}
  Status Begin() { return Exec(db_, "BEGIN IMMEDIATE", "cannot start a write transaction"); }
  Status Commit() {
    Status s = Exec(db_, "COMMIT", "cannot commit");
    if (s.ok()) done_ = true;
    return s;
  }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }

 private:
  sqlite3* db_;
  bool done_ = false;
};

// Maps a failed step of a write onto a status a caller can act on.
Status WriteError(sqlite3* db, std::string_view what) {
  const int code = sqlite3_errcode(db);
  std::string msg = std::string(what) + ": " + sqlite3_errmsg(db);
  if (code == SQLITE_FULL) return ResourceExhausted(msg);
  if (code == SQLITE_READONLY) return FailedPrecondition(msg);
  if (code == SQLITE_BUSY || code == SQLITE_LOCKED) return Unavailable(msg);
  if ((code & 0xff) == SQLITE_IOERR) return Unavailable(msg + kIoErrorHint);
  return Internal(msg);
}

std::string JoinIds(const std::vector<std::uint64_t>& ids) {
  std::ostringstream os;
  for (std::size_t i = 0; i < ids.size(); ++i) os << (i ? "," : "") << ids[i];
  return os.str();
}

std::vector<std::uint64_t> SplitIds(const std::string& s) {
  std::vector<std::uint64_t> ids;
  std::istringstream is(s);
  std::string part;
  while (std::getline(is, part, ',')) {
    if (!part.empty()) ids.push_back(std::stoull(part));
  }
  return ids;
}

std::uint64_t FileSize(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? static_cast<std::uint64_t>(st.st_size) : 0;
}

}  // namespace

const char* ViewSourceName(ViewSource source) {
  return source == ViewSource::kTeach ? "teach" : "correct";
}

namespace {

// What to do about a memory this process may read but not write.
std::string NotWritable(const std::string& path, const std::string& why) {
  return path + " cannot be written by orthonetd (uid " + std::to_string(::geteuid()) +
         "): " + why +
         ". Teaching needs write access to the file and to its folder (SQLite keeps " + path +
         "-wal and " + path +
         "-shm beside it): give the service's user that access, or set read_only = true to serve "
         "recognition from this memory without teaching; the file was left untouched";
}

// An SQLite URI for a file name (RFC 3986: '%', '?' and '#' escaped) with query parameters.
std::string FileUri(const std::string& path, const std::string& query) {
  std::string uri = "file:";
  for (char c : path) {
    if (c == '%' || c == '?' || c == '#') {
      char hex[4];
      std::snprintf(hex, sizeof hex, "%%%02X", static_cast<unsigned char>(c));
      uri += hex;
    } else {
      uri += c;
    }
  }
  return uri + "?" + query;
}

// Whether this process (its effective uid) may create files beside `path`, as SQLite must.
bool FolderWritable(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  const std::string folder =
      slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  return ::faccessat(AT_FDCWD, folder.c_str(), W_OK, AT_EACCESS) == 0;
}

}  // namespace

StatusOr<std::unique_ptr<Database>> Database::Open(const std::string& path,
                                                   const DatabaseOptions& options) {
  if (options.read_only) return OpenReadOnly(path, options);
  const int flags =
      SQLITE_OPEN_READWRITE | (options.create ? SQLITE_OPEN_CREATE : 0) | SQLITE_OPEN_FULLMUTEX;
  StatusOr<std::unique_ptr<Database>> connected = Connect(path, path, flags, false, options);
  if (!connected.ok()) return connected.status();
  std::unique_ptr<Database> db = std::move(connected).value();
  sqlite3* raw = db->db_;
  // SQLite silently opens a file it may not write read-only; a daemon that cannot learn must
  // say so at start-up, not at the first Teach.
  if (sqlite3_db_readonly(raw, "main") == 1) {
    return FailedPrecondition(NotWritable(path, "the file is read-only for this user"));
  }
  if (Status s = db->Identify(); !s.ok()) return s;
  if (Status s = Exec(raw, "PRAGMA journal_mode=WAL", "cannot enable WAL"); !s.ok()) {
    // A file in rollback mode (copied, restored) needs to create its -wal beside it.
    const int code = sqlite3_errcode(raw);
    if ((code == SQLITE_READONLY || code == SQLITE_CANTOPEN) && !FolderWritable(path)) {
      return FailedPrecondition(NotWritable(path, "SQLite cannot create its files beside it (" +
                                                      s.message() +
                                                      "); the folder is read-only for this user"));
    }
    return s;
  }
  // FULL: the WAL is fsynced at every commit, so an acknowledged write survives power loss.
  if (Status s = Exec(raw, "PRAGMA synchronous=FULL; PRAGMA foreign_keys=ON", "pragmas"); !s.ok()) {
    return s;
  }
  if (Status s = db->Migrate(); !s.ok()) return s;
  return db;
}

StatusOr<std::unique_ptr<Database>> Database::OpenReadOnly(const std::string& path,
                                                           const DatabaseOptions& options) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    return FailedPrecondition("read_only: " + path + " does not exist (" + std::strerror(errno) +
                              "); a read-only memory must have been taught before");
  }
  // An interrupted write in rollback mode: only a writer may roll it back, and an immutable
  // reader would ignore the journal and read the half-written pages.
  if (FileSize(path + "-journal") > 0) {
    return FailedPrecondition(path + "-journal holds an interrupted write: open " + path +
                              " once without read_only so that SQLite rolls it back; the file "
                              "was left untouched");
  }
  // A WAL database is read through its -shm index, which SQLite creates beside the file (and
  // leaves there: a read-only connection cannot remove it). In a folder this process may not
  // write, the file can only be read as immutable (no locks, no -wal), which is exact only when
  // no -wal file holds commits that are not in the main file yet and nobody changes the file.
  const int flags = SQLITE_OPEN_READONLY | SQLITE_OPEN_URI | SQLITE_OPEN_FULLMUTEX;
  for (const char* query : {"mode=ro", "mode=ro&immutable=1"}) {
    const bool immutable = std::strstr(query, "immutable") != nullptr;
    if (immutable && FileSize(path + "-wal") > 0) {
      return FailedPrecondition(
          path + "-wal holds commits that are not in " + path +
          " yet, and this process cannot create " + path +
          "-shm to read them (the folder is read-only for uid " + std::to_string(::geteuid()) +
          "): stop every writer of the file cleanly (that merges the log), or make the folder "
          "writable; the file was left untouched");
    }
    StatusOr<std::unique_ptr<Database>> connected =
        Connect(path, FileUri(path, query), flags, true, options);
    if (!connected.ok()) return connected.status();
    std::unique_ptr<Database> db = std::move(connected).value();
    Status s = db->Identify();
    const int code = sqlite3_errcode(db->db_);
    if (!s.ok() && !immutable && (code == SQLITE_READONLY || code == SQLITE_CANTOPEN) &&
        !FolderWritable(path)) {
      continue;
    }
    if (!s.ok()) return s;
    db->immutable_ = immutable;
    if (Status c = db->CheckSchema(); !c.ok()) return c;
    return db;
  }
  return Internal("unreachable");
}

StatusOr<std::unique_ptr<Database>> Database::Connect(const std::string& path,
                                                      const std::string& name, int flags,
                                                      bool read_only,
                                                      const DatabaseOptions& options) {
  sqlite3* raw = nullptr;
  if (sqlite3_open_v2(name.c_str(), &raw, flags, nullptr) != SQLITE_OK) {
    std::string msg = raw ? sqlite3_errmsg(raw) : "out of memory";
    sqlite3_close(raw);
    return FailedPrecondition("cannot open database " + path + (read_only ? " read-only: " : ": ") +
                              msg);
  }
  std::unique_ptr<Database> db(new Database(path, name, raw, read_only));
  sqlite3_busy_timeout(raw, options.busy_timeout_ms);
  sqlite3_extended_result_codes(raw, 0);
  return db;
}

// Refuses a file that is not an orthonet memory, before anything writes to it.
Status Database::Identify() const {
  Stmt q(db_, "SELECT count(*) FROM sqlite_master");
  if (!q.prepared() || q.Step() != SQLITE_ROW) {
    const int code = sqlite3_errcode(db_);
    if (!read_only_ && (code == SQLITE_READONLY || code == SQLITE_CANTOPEN) &&
        !FolderWritable(path_)) {
      return FailedPrecondition(
          NotWritable(path_, std::string("SQLite cannot create its files beside it (") +
                                 sqlite3_errmsg(db_) + "); the folder is read-only for this user"));
    }
    return FailedPrecondition(path_ + " is not a usable SQLite database (" + sqlite3_errmsg(db_) +
                              "); the file was left untouched");
  }
  const std::int64_t objects = q.Int(0);
  Stmt a(db_, "PRAGMA application_id");
  a.Step();
  const std::int64_t app = a.Int(0);
  if (objects > 0 && app != kApplicationId) {
    return FailedPrecondition(path_ +
                              " is an SQLite database but not an orthonet memory "
                              "(application_id " +
                              std::to_string(app) + "); the file was left untouched");
  }
  if (read_only_ && objects == 0) {
    return FailedPrecondition("read_only: " + path_ +
                              " is empty, not an orthonet memory; a read-only memory must have "
                              "been taught before");
  }
  return Status::Ok();
}

// The schema version the file holds (0 for a new file); refuses one newer than this build.
StatusOr<int> Database::StoredSchemaVersion() const {
  int version = 0;
  Stmt t(db_, "SELECT count(*) FROM sqlite_master WHERE type='table' AND name='orthonet_schema'");
  t.Step();
  if (t.Int(0) > 0) {
    Stmt v(db_, "SELECT version FROM orthonet_schema");
    if (v.Step() != SQLITE_ROW) return FailedPrecondition(path_ + ": schema version row missing");
    version = static_cast<int>(v.Int(0));
  }
  if (version > kSchemaVersion) {
    return FailedPrecondition(path_ + " has schema version " + std::to_string(version) +
                              ", newer than this orthonetd understands (" +
                              std::to_string(kSchemaVersion) + "); upgrade orthonetd");
  }
  return version;
}

// A read-only memory is never migrated: its schema must be the one this build writes.
Status Database::CheckSchema() {
  StatusOr<int> stored = StoredSchemaVersion();
  if (!stored.ok()) return stored.status();
  const int version = *stored;
  if (version != kSchemaVersion) {
    return FailedPrecondition(path_ + " has schema version " + std::to_string(version) +
                              " and this orthonetd uses " + std::to_string(kSchemaVersion) +
                              "; a read-only memory is never migrated: open it once without "
                              "read_only (or use a matching orthonetd)");
  }
  schema_version_ = version;
  return Status::Ok();
}

Status Database::CheckWritable() const {
  if (!read_only_) return Status::Ok();
  return FailedPrecondition(
      "this memory is read-only (orthonetd runs with read_only = true on " + path_ +
      "): it recognises but does not learn; restart orthonetd without read_only, on a writable "
      "file, to teach, correct or change it");
}

Database::~Database() { sqlite3_close_v2(db_); }

Status Database::Migrate() {
  std::lock_guard lock(mu_);
  Transaction tx(db_);
  if (Status s = tx.Begin(); !s.ok()) return s;
  StatusOr<int> stored = StoredSchemaVersion();
  if (!stored.ok()) return stored.status();
  const int version = *stored;
  for (int v = version; v < kSchemaVersion; ++v) {
    if (Status s = Exec(db_, kMigrations[v], "schema migration"); !s.ok()) return s;
  }
  if (version < kSchemaVersion) {
    Stmt u(db_, "UPDATE orthonet_schema SET version = ?");
    if (u.Bind(1, std::int64_t{kSchemaVersion}).Step() != SQLITE_DONE) {
      return u.Error("schema version update");
    }
    const std::string pragma = "PRAGMA application_id=" + std::to_string(kApplicationId);
    if (Status s = Exec(db_, pragma.c_str(), "application id"); !s.ok()) return s;
  }
  if (Status s = tx.Commit(); !s.ok()) return s;
  schema_version_ = kSchemaVersion;
  return Status::Ok();
}

StatusOr<InsertResult> Database::InsertViews(std::string_view category, ViewSource source,
                                             std::string_view encoder,
                                             std::span<const NewView> views,
                                             std::string_view client, std::string_view request_id) {
  if (Status w = CheckWritable(); !w.ok()) return w;
  std::lock_guard lock(mu_);
  Transaction tx(db_);
  if (Status s = tx.Begin(); !s.ok()) return s;

  if (!request_id.empty()) {
    Stmt r(db_,
           "SELECT category, created, view_ids, category_views FROM requests "
           "WHERE request_id = ?");
    if (r.Bind(1, request_id).Step() == SQLITE_ROW) {
      InsertResult prior;
      prior.category = r.Text(0);
      if (prior.category != category) {
        return InvalidArgument("request_id '" + std::string(request_id) +
                               "' was already used for category '" + prior.category +
                               "'; use a new request_id for a new request");
      }
      prior.created = r.Int(1) != 0;
      prior.view_ids = SplitIds(r.Text(2));
      prior.category_views = static_cast<std::uint64_t>(r.Int(3));
      prior.replayed = true;
      return prior;
    }
  }

  const std::int64_t now = static_cast<std::int64_t>(std::time(nullptr));
  InsertResult result;
  result.category = std::string(category);
  std::int64_t category_id = 0;
  {
    Stmt f(db_, "SELECT id FROM categories WHERE name = ?");
    if (f.Bind(1, category).Step() == SQLITE_ROW) {
      category_id = f.Int(0);
    } else {
      Stmt c(db_, "INSERT INTO categories(name, created_at, updated_at) VALUES (?, ?, ?)");
      if (c.Bind(1, category).Bind(2, now).Bind(3, now).Step() != SQLITE_DONE) {
        return WriteError(db_, "cannot create category");
      }
      category_id = sqlite3_last_insert_rowid(db_);
      result.created = true;
    }
  }
  Stmt ins(db_,
           "INSERT INTO views(category_id, source, encoder, descriptor, cloud_xyz, cloud_rgb, "
           "frame_id, n_points, client, request_id, created_at) "
           "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  if (!ins.prepared()) return ins.Error("cannot prepare view insert");
  for (const NewView& v : views) {
    ins.Reset();
    ins.Bind(1, category_id)
        .Bind(2, ViewSourceName(source))
        .Bind(3, encoder)
        .BindBlob(4, v.descriptor.data(), v.descriptor.size() * sizeof(float))
        .BindBlob(5, v.xyz.data(), v.xyz.size() * sizeof(float))
        .BindBlob(6, v.rgb.data(), v.rgb.size())
        .Bind(7, v.frame_id)
        .Bind(8, static_cast<std::int64_t>(v.xyz.size() / 3))
        .Bind(9, client)
        .Bind(10, request_id)
        .Bind(11, now);
    if (ins.Step() != SQLITE_DONE) return WriteError(db_, "cannot store view");
    result.view_ids.push_back(static_cast<std::uint64_t>(sqlite3_last_insert_rowid(db_)));
  }
  {
    Stmt u(db_, "UPDATE categories SET updated_at = ? WHERE id = ?");
    if (u.Bind(1, now).Bind(2, category_id).Step() != SQLITE_DONE) {
      return WriteError(db_, "cannot update category");
    }
    Stmt n(db_, "SELECT count(*) FROM views WHERE category_id = ?");
    n.Bind(1, category_id).Step();
    result.category_views = static_cast<std::uint64_t>(n.Int(0));
  }
  if (!request_id.empty()) {
    Stmt r(db_,
           "INSERT INTO requests(request_id, category, created, view_ids, category_views, "
           "created_at) VALUES (?, ?, ?, ?, ?, ?)");
    r.Bind(1, request_id)
        .Bind(2, category)
        .Bind(3, std::int64_t{result.created})
        .Bind(4, JoinIds(result.view_ids))
        .Bind(5, static_cast<std::int64_t>(result.category_views))
        .Bind(6, now);
    if (r.Step() != SQLITE_DONE) return WriteError(db_, "cannot record request id");
  }
  if (Status s = tx.Commit(); !s.ok()) return s;
  return result;
}

Status Database::ForEachView(const std::function<void(LoadedView&&)>& fn) const {
  std::lock_guard lock(mu_);
  Stmt q(db_,
         "SELECT v.id, c.name, v.encoder, v.descriptor FROM views v "
         "JOIN categories c ON c.id = v.category_id ORDER BY v.id");
  if (!q.prepared()) return q.Error("cannot read views");
  int rc;
  while ((rc = q.Step()) == SQLITE_ROW) {
    fn(LoadedView{static_cast<std::uint64_t>(q.Int(0)), q.Text(1), q.Text(2), q.Floats(3)});
  }
  if (rc != SQLITE_DONE) return q.Error("cannot read views");
  return Status::Ok();
}

StatusOr<std::uint64_t> Database::Reencode(
    std::string_view encoder,
    const std::function<StatusOr<std::vector<float>>(const RawView&)>& encode,
    const std::function<void(std::uint64_t, std::uint64_t)>& progress) {
  if (Status w = CheckWritable(); !w.ok()) return w;
  std::lock_guard lock(mu_);
  Transaction tx(db_);
  if (Status s = tx.Begin(); !s.ok()) return s;
  std::uint64_t total = 0;
  {
    Stmt n(db_, "SELECT count(*) FROM views");
    n.Step();
    total = static_cast<std::uint64_t>(n.Int(0));
  }
  Stmt q(db_, "SELECT id, cloud_xyz, cloud_rgb, frame_id FROM views ORDER BY id");
  Stmt u(db_, "UPDATE views SET descriptor = ?, encoder = ? WHERE id = ?");
  std::uint64_t done = 0;
  int rc;
  while ((rc = q.Step()) == SQLITE_ROW) {
    RawView raw{static_cast<std::uint64_t>(q.Int(0)), q.Floats(1), q.Bytes(2), q.Text(3)};
    StatusOr<std::vector<float>> d = encode(raw);
    if (!d.ok()) {
      return Status(d.status().code(),
                    "view " + std::to_string(raw.id) + ": " + d.status().message());
    }
    u.Reset();
    u.BindBlob(1, d->data(), d->size() * sizeof(float))
        .Bind(2, encoder)
        .Bind(3, static_cast<std::int64_t>(raw.id));
    if (u.Step() != SQLITE_DONE) return WriteError(db_, "cannot update view");
    ++done;
    if (progress) progress(done, total);
  }
  if (rc != SQLITE_DONE) return q.Error("cannot read views");
  if (Status s = tx.Commit(); !s.ok()) return s;
  return done;
}

StatusOr<std::vector<CategoryRecord>> Database::ListCategories() const {
  std::lock_guard lock(mu_);
  Stmt q(db_,
         "SELECT c.name, count(v.id), "
         "coalesce(sum(v.source = 'teach'), 0), coalesce(sum(v.source = 'correct'), 0), "
         "c.created_at, c.updated_at FROM categories c "
         "LEFT JOIN views v ON v.category_id = c.id GROUP BY c.id ORDER BY c.name");
  std::vector<CategoryRecord> out;
  int rc;
  while ((rc = q.Step()) == SQLITE_ROW) {
    out.push_back({q.Text(0), static_cast<std::uint64_t>(q.Int(1)),
                   static_cast<std::uint64_t>(q.Int(2)), static_cast<std::uint64_t>(q.Int(3)),
                   q.Int(4), q.Int(5)});
  }
  if (rc != SQLITE_DONE) return q.Error("cannot list categories");
  return out;
}

StatusOr<std::pair<CategoryRecord, std::vector<ViewRecord>>> Database::GetCategory(
    std::string_view category) const {
  std::lock_guard lock(mu_);
  std::pair<CategoryRecord, std::vector<ViewRecord>> out;
  Stmt c(db_, "SELECT c.id, c.name, c.created_at, c.updated_at FROM categories c WHERE c.name = ?");
  if (c.Bind(1, category).Step() != SQLITE_ROW) {
    return NotFound("no category '" + std::string(category) +
                    "' (ListCategories shows the learned ones; labels are case sensitive)");
  }
  out.first.name = c.Text(1);
  out.first.created_at = c.Int(2);
  out.first.updated_at = c.Int(3);
  Stmt q(db_,
         "SELECT id, source, encoder, n_points, frame_id, client, coalesce(request_id, ''), "
         "created_at FROM views WHERE category_id = ? ORDER BY id");
  q.Bind(1, c.Int(0));
  int rc;
  while ((rc = q.Step()) == SQLITE_ROW) {
    ViewRecord v;
    v.id = static_cast<std::uint64_t>(q.Int(0));
    v.source = q.Text(1) == "correct" ? ViewSource::kCorrect : ViewSource::kTeach;
    v.encoder = q.Text(2);
    v.points = static_cast<std::uint64_t>(q.Int(3));
    v.frame_id = q.Text(4);
    v.client = q.Text(5);
    v.request_id = q.Text(6);
    v.created_at = q.Int(7);
    ++out.first.views;
    ++(v.source == ViewSource::kTeach ? out.first.taught_views : out.first.corrected_views);
    out.second.push_back(std::move(v));
  }
  if (rc != SQLITE_DONE) return q.Error("cannot read views");
  return out;
}

StatusOr<std::uint64_t> Database::DeleteCategory(std::string_view category) {
  if (Status w = CheckWritable(); !w.ok()) return w;
  std::lock_guard lock(mu_);
  Transaction tx(db_);
  if (Status s = tx.Begin(); !s.ok()) return s;
  Stmt f(db_, "SELECT id FROM categories WHERE name = ?");
  if (f.Bind(1, category).Step() != SQLITE_ROW) {
    return NotFound("no category '" + std::string(category) + "'; nothing was removed");
  }
  const std::int64_t id = f.Int(0);
  Stmt d(db_, "DELETE FROM views WHERE category_id = ?");
  if (d.Bind(1, id).Step() != SQLITE_DONE) return WriteError(db_, "cannot remove views");
  const auto removed = static_cast<std::uint64_t>(sqlite3_changes(db_));
  Stmt c(db_, "DELETE FROM categories WHERE id = ?");
  if (c.Bind(1, id).Step() != SQLITE_DONE) return WriteError(db_, "cannot remove category");
  Stmt r(db_, "DELETE FROM requests WHERE category = ?");
  if (r.Bind(1, category).Step() != SQLITE_DONE) return WriteError(db_, "cannot remove requests");
  if (Status s = tx.Commit(); !s.ok()) return s;
  return removed;
}

StatusOr<DeletedView> Database::DeleteView(std::uint64_t view_id) {
  if (Status w = CheckWritable(); !w.ok()) return w;
  std::lock_guard lock(mu_);
  Transaction tx(db_);
  if (Status s = tx.Begin(); !s.ok()) return s;
  Stmt f(db_,
         "SELECT c.id, c.name FROM views v JOIN categories c ON c.id = v.category_id "
         "WHERE v.id = ?");
  if (f.Bind(1, static_cast<std::int64_t>(view_id)).Step() != SQLITE_ROW) {
    return NotFound("no stored view " + std::to_string(view_id) +
                    "; GetCategory lists a category's view ids");
  }
  const std::int64_t category_id = f.Int(0);
  DeletedView result{f.Text(1), 0};
  Stmt d(db_, "DELETE FROM views WHERE id = ?");
  if (d.Bind(1, static_cast<std::int64_t>(view_id)).Step() != SQLITE_DONE) {
    return WriteError(db_, "cannot remove view");
  }
  Stmt n(db_, "SELECT count(*) FROM views WHERE category_id = ?");
  n.Bind(1, category_id).Step();
  result.category_views = static_cast<std::uint64_t>(n.Int(0));
  const std::int64_t now = static_cast<std::int64_t>(std::time(nullptr));
  Stmt u(db_, result.category_views == 0 ? "DELETE FROM categories WHERE id = ?2"
                                         : "UPDATE categories SET updated_at = ?1 WHERE id = ?2");
  if (u.Bind(1, now).Bind(2, category_id).Step() != SQLITE_DONE) {
    return WriteError(db_, "cannot update category");
  }
  if (Status s = tx.Commit(); !s.ok()) return s;
  return result;
}

StatusOr<RenameResult> Database::RenameCategory(std::string_view from, std::string_view to) {
  if (Status w = CheckWritable(); !w.ok()) return w;
  if (from == to) return InvalidArgument("'" + std::string(from) + "' is already its name");
  std::lock_guard lock(mu_);
  Transaction tx(db_);
  if (Status s = tx.Begin(); !s.ok()) return s;
  Stmt f(db_, "SELECT id FROM categories WHERE name = ?");
  if (f.Bind(1, from).Step() != SQLITE_ROW) {
    return NotFound("no category '" + std::string(from) + "'; nothing was renamed");
  }
  const std::int64_t from_id = f.Int(0);
  const std::int64_t now = static_cast<std::int64_t>(std::time(nullptr));
  RenameResult result;
  Stmt t(db_, "SELECT id FROM categories WHERE name = ?");
  std::int64_t to_id = from_id;
  if (t.Bind(1, to).Step() == SQLITE_ROW) {
    to_id = t.Int(0);
    result.merged = true;
    Stmt m(db_, "UPDATE views SET category_id = ? WHERE category_id = ?");
    if (m.Bind(1, to_id).Bind(2, from_id).Step() != SQLITE_DONE) {
      return WriteError(db_, "cannot move views");
    }
    result.moved_views = static_cast<std::uint64_t>(sqlite3_changes(db_));
    Stmt d(db_, "DELETE FROM categories WHERE id = ?");
    if (d.Bind(1, from_id).Step() != SQLITE_DONE) return WriteError(db_, "cannot merge category");
  } else {
    Stmt r(db_, "UPDATE categories SET name = ? WHERE id = ?");
    if (r.Bind(1, to).Bind(2, from_id).Step() != SQLITE_DONE) {
      return WriteError(db_, "cannot rename category");
    }
  }
  Stmt u(db_, "UPDATE categories SET updated_at = ? WHERE id = ?");
  if (u.Bind(1, now).Bind(2, to_id).Step() != SQLITE_DONE) {
    return WriteError(db_, "cannot update category");
  }
  Stmt q(db_, "UPDATE requests SET category = ? WHERE category = ?");
  if (q.Bind(1, to).Bind(2, from).Step() != SQLITE_DONE) {
    return WriteError(db_, "cannot update requests");
  }
  Stmt n(db_, "SELECT count(*) FROM views WHERE category_id = ?");
  n.Bind(1, to_id).Step();
  result.category_views = static_cast<std::uint64_t>(n.Int(0));
  if (!result.merged) result.moved_views = result.category_views;
  if (Status s = tx.Commit(); !s.ok()) return s;
  return result;
}

StatusOr<std::vector<std::pair<std::string, std::uint64_t>>> Database::EncoderCounts() const {
  std::lock_guard lock(mu_);
  Stmt q(db_, "SELECT encoder, count(*) FROM views GROUP BY encoder ORDER BY encoder");
  std::vector<std::pair<std::string, std::uint64_t>> out;
  int rc;
  while ((rc = q.Step()) == SQLITE_ROW) {
    out.emplace_back(q.Text(0), static_cast<std::uint64_t>(q.Int(1)));
  }
  if (rc != SQLITE_DONE) return q.Error("cannot count views");
  return out;
}

StatusOr<std::uint64_t> Database::CountViews() const {
  std::lock_guard lock(mu_);
  Stmt q(db_, "SELECT count(*) FROM views");
  if (q.Step() != SQLITE_ROW) return q.Error("cannot count views");
  return static_cast<std::uint64_t>(q.Int(0));
}

StatusOr<std::int64_t> Database::DataVersion() const {
  std::lock_guard lock(mu_);
  Stmt q(db_, "PRAGMA data_version");
  if (q.Step() != SQLITE_ROW) return q.Error("cannot read data_version");
  return q.Int(0);
}

StatusOr<std::uint64_t> Database::Backup(const std::string& destination) const {
  if (::access(destination.c_str(), F_OK) == 0) {
    return AlreadyExists(destination +
                         " exists already; choose a new name (backups never overwrite)");
  }
  sqlite3* reader = nullptr;
  // The way this connection was opened (an immutable read-only memory cannot be read otherwise).
  const int flags = SQLITE_OPEN_READONLY | (read_only_ ? SQLITE_OPEN_URI : 0);
  if (sqlite3_open_v2(read_only_ ? open_name_.c_str() : path_.c_str(), &reader, flags, nullptr) !=
      SQLITE_OK) {
    std::string msg = reader ? sqlite3_errmsg(reader) : "out of memory";
    sqlite3_close(reader);
    return Internal("cannot open " + path_ + " for the backup: " + msg);
  }
  sqlite3_busy_timeout(reader, 5000);
  Status result = Status::Ok();
  {
    Stmt v(reader, "VACUUM INTO ?");
    if (!v.prepared()) {
      result = v.Error("cannot prepare the backup");
    } else if (v.Bind(1, destination).Step() != SQLITE_DONE) {
      const int code = sqlite3_errcode(reader);
      std::string msg = "backup to " + destination + " failed: " + sqlite3_errmsg(reader);
      result = code == SQLITE_FULL       ? ResourceExhausted(msg)
               : code == SQLITE_CANTOPEN ? FailedPrecondition(msg + " (is the folder writable?)")
                                         : Internal(msg);
    }
  }
  sqlite3_close_v2(reader);
  if (!result.ok()) {
    ::unlink(destination.c_str());
    return result;
  }
  return FileSize(destination);
}

std::uint64_t Database::FileBytes() const { return FileSize(path_) + FileSize(path_ + "-wal"); }

}  // namespace orthonet
