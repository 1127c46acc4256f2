// Database: orthonet's learned memory on disk (SQLite). The one place that knows SQL. Every write
// is one transaction, committed with synchronous=FULL in WAL mode before the call returns, so a
// write that returned OK survives a crash of the process and a power loss. Thread safe: one
// connection, serialised by a mutex.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "orthonet/core/status.h"

struct sqlite3;

namespace orthonet {

enum class ViewSource { kTeach, kCorrect };
const char* ViewSourceName(ViewSource source);

// A view to store: its descriptor and the raw cloud it came from (kept so the memory can be
// re-encoded when the encoder changes).
struct NewView {
  std::vector<float> descriptor;
  std::vector<float> xyz;         // flat x, y, z
  std::vector<std::uint8_t> rgb;  // empty or 3 per point
  std::string frame_id;
};

struct InsertResult {
  std::string category;
  bool created = false;
  std::vector<std::uint64_t> view_ids;
  std::uint64_t category_views = 0;
  // True when the request_id had been applied before: nothing was written, and this is the answer
  // that was given then.
  bool replayed = false;
};

// One stored view as loaded at start-up (no raw cloud: it is only read for re-encoding).
struct LoadedView {
  std::uint64_t id;
  std::string category;
  std::string encoder;
  std::vector<float> descriptor;
};

// A stored view's raw cloud, as taught (for re-encoding).
struct RawView {
  std::uint64_t id;
  std::vector<float> xyz;
  std::vector<std::uint8_t> rgb;
  std::string frame_id;
};

struct CategoryRecord {
  std::string name;
  std::uint64_t views = 0;
  std::uint64_t taught_views = 0;
  std::uint64_t corrected_views = 0;
  std::int64_t created_at = 0;
  std::int64_t updated_at = 0;
};

// One stored view's metadata (no descriptor, no cloud), for operators.
struct ViewRecord {
  std::uint64_t id = 0;
  ViewSource source = ViewSource::kTeach;
  std::string encoder;
  std::uint64_t points = 0;
  std::string frame_id;
  std::string client;
  std::string request_id;
  std::int64_t created_at = 0;
};

struct DeletedView {
  std::string category;
  // Views the category still holds; 0 means the category was removed with its last view.
  std::uint64_t category_views = 0;
};

struct RenameResult {
  // True when the target category existed and the views were merged into it.
  bool merged = false;
  std::uint64_t moved_views = 0;
  std::uint64_t category_views = 0;
};

struct DatabaseOptions {
  // How long a writer waits for another process's lock before giving up (SQLite busy_timeout).
  int busy_timeout_ms = 5000;
  // Create the file if it does not exist.
  bool create = true;
  // Serve an existing memory without ever writing to it (a frozen memory, a read-only mount):
  // every write fails with FAILED_PRECONDITION, the file is never modified, no schema migration.
  bool read_only = false;
};

class Database {
 public:
  // The schema version this build writes; older files are migrated on open.
  static constexpr int kSchemaVersion = 1;

  // Opens (and creates or migrates) the database. Fails with FAILED_PRECONDITION, leaving the file
  // untouched, when the file is not an orthonet database, comes from a newer orthonet, or (unless
  // options.read_only) cannot be written by this process.
  static StatusOr<std::unique_ptr<Database>> Open(const std::string& path,
                                                  const DatabaseOptions& options = {});
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  const std::string& path() const { return path_; }
  int schema_version() const { return schema_version_; }
  bool read_only() const { return read_only_; }
  // Read-only and opened immutable (the folder is not writable for this process, so SQLite cannot
  // keep its -shm index): no locks, changes by other processes are not seen.
  bool immutable() const { return immutable_; }
  // FAILED_PRECONDITION naming the file when it was opened read-only, OK otherwise; every write
  // checks it first.
  Status CheckWritable() const;

  // Stores views under a category (created if new) in one transaction. With a non-empty
  // request_id that was seen before, nothing is written and the first result is returned.
  StatusOr<InsertResult> InsertViews(std::string_view category, ViewSource source,
                                     std::string_view encoder, std::span<const NewView> views,
                                     std::string_view client, std::string_view request_id);

  // Calls fn for every stored view, in id order.
  Status ForEachView(const std::function<void(LoadedView&&)>& fn) const;

  // Replaces every view's descriptor with encode(raw view) and its fingerprint with `encoder`, in
  // one transaction: either every view is re-encoded or none is. Returns the number of views.
  StatusOr<std::uint64_t> Reencode(
      std::string_view encoder,
      const std::function<StatusOr<std::vector<float>>(const RawView&)>& encode,
      const std::function<void(std::uint64_t done, std::uint64_t total)>& progress = {});

  StatusOr<std::vector<CategoryRecord>> ListCategories() const;
  // One category's record and its views in id order; NOT_FOUND if there is no such category.
  StatusOr<std::pair<CategoryRecord, std::vector<ViewRecord>>> GetCategory(
      std::string_view category) const;

  // Removes a category and all its views (one transaction); returns how many views went.
  // NOT_FOUND if there is no such category. Request ids recorded for it are forgotten too, so a
  // retried Teach after a forget is applied again instead of answering with deleted view ids.
  StatusOr<std::uint64_t> DeleteCategory(std::string_view category);
  // Removes one view; a category left without views is removed too. NOT_FOUND if no such view.
  StatusOr<DeletedView> DeleteView(std::uint64_t view_id);
  // Renames a category; if `to` exists already, the views of `from` are merged into it. NOT_FOUND
  // if `from` does not exist; INVALID_ARGUMENT if from == to.
  StatusOr<RenameResult> RenameCategory(std::string_view from, std::string_view to);
  // Number of stored views per encoder fingerprint.
  StatusOr<std::vector<std::pair<std::string, std::uint64_t>>> EncoderCounts() const;
  StatusOr<std::uint64_t> CountViews() const;

  // Changes whenever another connection (another process sharing the file) commits; unchanged by
  // this connection's own commits (SQLite PRAGMA data_version).
  StatusOr<std::int64_t> DataVersion() const;

  // Writes a consistent copy of the whole database to `destination` (which must not exist) with
  // VACUUM INTO on a separate read connection: a snapshot of one instant, taken while this
  // connection goes on committing (WAL readers do not block the writer). The copy is a normal
  // orthonet database: to restore, stop the daemon and put it in place of the database file.
  StatusOr<std::uint64_t> Backup(const std::string& destination) const;

  // Bytes of the database file plus its write-ahead log.
  std::uint64_t FileBytes() const;

 private:
  Database(std::string path, std::string open_name, sqlite3* db, bool read_only)
      : path_(std::move(path)), open_name_(std::move(open_name)), db_(db), read_only_(read_only) {}
  // One SQLite connection to `name` (the path, or a file: URI for it) with this class's settings.
  static StatusOr<std::unique_ptr<Database>> Connect(const std::string& path,
                                                     const std::string& name, int flags,
                                                     bool read_only,
                                                     const DatabaseOptions& options);
  static StatusOr<std::unique_ptr<Database>> OpenReadOnly(const std::string& path,
                                                          const DatabaseOptions& options);
  Status Identify() const;
  StatusOr<int> StoredSchemaVersion() const;
  Status Migrate();
  Status CheckSchema();

  std::string path_;
  // What sqlite3_open_v2 was given: the path, or a file: URI for it (read-only mode).
  std::string open_name_;
  sqlite3* db_;
  bool read_only_ = false;
  bool immutable_ = false;
  int schema_version_ = 0;
  mutable std::mutex mu_;
};

}  // namespace orthonet
