// MemoryStore: what orthonetd needs of the place its learned memory lives — load it, append
// views, edit it, apply a request id once, follow other writers' commits, back it up. The daemon
// and the tools see only this interface; storage/src/sql/ holds the SQL once, over a dialect per
// backend (SQLite: storage/src/sqlite/, PostgreSQL: storage/src/postgres/). Every write is one
// transaction that is durable before the call returns: a write that returned OK survives a crash
// of the process and a power loss. Every write also appends one entry to the memory's change
// log, in commit order; the entry's sequence number is the memory version that write created, so
// that a process holding the memory in RAM can replay other processes' writes instead of
// reloading. Implementations are thread safe.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "orthonet/core/status.h"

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
  // The physical object it shows, as the teacher named it ('' = a view of its own): the open
  // set's calibration compares a view with the category's other objects.
  std::string object;
};

struct InsertResult {
  std::string category;
  bool created = false;
  std::vector<std::uint64_t> view_ids;
  std::uint64_t category_views = 0;
  // True when the request_id had been applied before: nothing was written, and this is the answer
  // that was given then.
  bool replayed = false;
  // The memory version this write created (its change's sequence); when replayed, the version
  // at which the first one was committed.
  std::uint64_t version = 0;
};

// One stored view as loaded at start-up (no raw cloud: it is only read for re-encoding).
struct LoadedView {
  std::uint64_t id;
  std::string category;
  std::string encoder;
  std::vector<float> descriptor;
  std::string object;  // NewView::object
};

// A stored view's raw cloud, as taught (for re-encoding).
struct RawView {
  std::uint64_t id;
  std::vector<float> xyz;
  std::vector<std::uint8_t> rgb;
  std::string frame_id;
};

// One stored view's raw cloud with its category (GetViewImages draws what the encoder saw).
struct StoredViewCloud {
  std::string category;
  RawView raw;
};

struct CategoryRecord {
  std::string name;
  std::uint64_t views = 0;
  std::uint64_t taught_views = 0;
  std::uint64_t corrected_views = 0;
  std::int64_t created_at = 0;
  std::int64_t updated_at = 0;
  // The objects its views show (NewView::object; a view without one counts as one).
  std::uint64_t objects = 0;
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
  std::string object;  // NewView::object
};

struct DeletedView {
  std::string category;
  // Views the category still holds; 0 means the category was removed with its last view.
  std::uint64_t category_views = 0;
  std::uint64_t version = 0;
};

struct ForgottenCategory {
  std::uint64_t views = 0;  // how many views went with it
  std::uint64_t version = 0;
};

struct RenameResult {
  // True when the target category existed and the views were merged into it.
  bool merged = false;
  std::uint64_t moved_views = 0;
  std::uint64_t category_views = 0;
  std::uint64_t version = 0;
};

// One entry of the change log: what one committed write did, enough for a process that holds
// the memory in RAM to do the same (new views are read back by id with LoadViews).
enum class ChangeKind {
  kViews,           // views added to `category` (Teach, Correct): view_ids
  kForgetCategory,  // `category` and all its views removed
  kDeleteView,      // view_ids[0] removed from `category`
  kRenameCategory,  // `category` renamed to `target` (merged when `target` existed)
  kClassifier,      // the classifier head was saved or removed
  kReencode,        // every descriptor replaced: read the memory again
};
const char* ChangeKindName(ChangeKind kind);

struct MemoryChange {
  std::uint64_t version = 0;
  ChangeKind kind = ChangeKind::kViews;
  std::string category;
  std::string target;
  std::vector<std::uint64_t> view_ids;
};

// The trained classifier head over the memory's descriptors (core's DescriptorClassifier), with
// what it was trained on. At most one per memory.
struct ClassifierRecord {
  // The memory fingerprint of the descriptors it was trained on (encoder and stored frames).
  std::string encoder;
  std::uint64_t views = 0;         // stored views it was trained on
  std::uint64_t last_view_id = 0;  // the highest view id then: the memory version it saw
  // Output i's category; "" once that category was forgotten (the output is then never chosen).
  // A rename renames it here too, in the same transaction.
  std::vector<std::string> categories;
  std::string weights;  // DescriptorClassifier::Serialize
  std::string report;   // how it was trained and scored, for operators (JSON)
  std::int64_t trained_at = 0;
};

// The whole memory as stored, for copying it between stores and backends (memory_copy.h):
// categories with their times, views with their ids and raw clouds, the applied request ids and
// the classifier head. A store hands them to a MemoryExport in that order.
struct StoredCategory {
  std::string name;
  std::int64_t created_at = 0;
  std::int64_t updated_at = 0;
};

struct StoredView {
  std::uint64_t id = 0;
  std::string category;
  ViewSource source = ViewSource::kTeach;
  std::string encoder;
  std::vector<float> descriptor;
  std::vector<float> xyz;
  std::vector<std::uint8_t> rgb;
  std::string frame_id;
  std::string client;
  std::string request_id;
  std::int64_t created_at = 0;
  std::string object;
};

struct StoredRequest {
  std::string request_id;
  std::string category;
  bool created = false;
  std::vector<std::uint64_t> view_ids;
  std::uint64_t category_views = 0;
  std::int64_t created_at = 0;
};

class MemoryExport {
 public:
  virtual ~MemoryExport() = default;
  virtual Status Category(const StoredCategory& category) = 0;
  virtual Status View(const StoredView& view) = 0;
  virtual Status Request(const StoredRequest& request) = 0;
  virtual Status Classifier(const ClassifierRecord& record) = 0;
};

struct StoreOptions {
  // How long a writer waits for another process's lock before giving up.
  int busy_timeout_ms = 5000;
  // SQLite: how often WaitForChange looks at the change log (PostgreSQL is notified instead).
  std::chrono::milliseconds change_poll_interval{100};
  // Create the memory if it does not exist.
  bool create = true;
  // Serve an existing memory without ever writing to it (a frozen memory, a read-only mount):
  // every write fails with FAILED_PRECONDITION, nothing is modified, no schema migration.
  bool read_only = false;
};

class MemoryStore {
 public:
  // The schema version this build writes, the same for every backend; older memories are
  // migrated on open, newer ones refused.
  static constexpr int kSchemaVersion = 4;

  virtual ~MemoryStore() = default;

  // Where the memory lives, as given to OpenMemoryStore (a file path for SQLite).
  virtual const std::string& path() const = 0;
  virtual int schema_version() const = 0;
  virtual bool read_only() const = 0;
  // Read-only and blind to other writers: commits by other processes are never seen (SQLite: a
  // file opened immutable because its folder is not writable).
  virtual bool immutable() const = 0;
  // FAILED_PRECONDITION naming the memory when it was opened read-only, OK otherwise; every write
  // checks it first.
  virtual Status CheckWritable() const = 0;

  // Stores views under a category (created if new) in one transaction. With a non-empty
  // request_id that was seen before, nothing is written and the first result is returned.
  virtual StatusOr<InsertResult> InsertViews(std::string_view category, ViewSource source,
                                             std::string_view encoder,
                                             std::span<const NewView> views,
                                             std::string_view client,
                                             std::string_view request_id) = 0;

  // Calls fn for every stored view, in id order, from one snapshot, and returns the memory
  // version of that snapshot (the last change it includes).
  virtual StatusOr<std::uint64_t> ReadSnapshot(
      const std::function<void(LoadedView&&)>& fn) const = 0;
  Status ForEachView(const std::function<void(LoadedView&&)>& fn) const {
    return ReadSnapshot(fn).status();
  }
  // The stored views among `ids` (views removed since are left out), in id order.
  virtual StatusOr<std::vector<LoadedView>> LoadViews(std::span<const std::uint64_t> ids) const = 0;
  // One stored view's cloud as taught and its category; NOT_FOUND (NoSuchView) if there is none.
  virtual StatusOr<StoredViewCloud> LoadViewCloud(std::uint64_t view_id) const = 0;

  // The change log: the memory version (the last committed change; 0 for none), and up to
  // `limit` changes after `version`, in order.
  virtual StatusOr<std::uint64_t> MemoryVersion() const = 0;
  virtual StatusOr<std::vector<MemoryChange>> ChangesAfter(std::uint64_t version,
                                                           std::size_t limit) const = 0;
  // Waits until the memory version may have passed `version` or `timeout` ran out; returns
  // whether a change was signalled (false: time ran out). Cheap to call in a loop: SQLite looks
  // at the version every StoreOptions::change_poll_interval, PostgreSQL waits for a
  // notification and looks at the version when none came. Never says false when a change
  // happened before or during the call; a spurious true is allowed.
  virtual StatusOr<bool> WaitForChange(std::uint64_t version,
                                       std::chrono::milliseconds timeout) const = 0;

  // Replaces every view's descriptor with encode(raw view) and its fingerprint with `encoder`, in
  // one transaction: either every view is re-encoded or none is. Returns the number of views.
  virtual StatusOr<std::uint64_t> Reencode(
      std::string_view encoder,
      const std::function<StatusOr<std::vector<float>>(const RawView&)>& encode,
      const std::function<void(std::uint64_t done, std::uint64_t total)>& progress = {}) = 0;

  virtual StatusOr<std::vector<CategoryRecord>> ListCategories() const = 0;
  // One category's record and its views in id order; NOT_FOUND if there is no such category.
  virtual StatusOr<std::pair<CategoryRecord, std::vector<ViewRecord>>> GetCategory(
      std::string_view category) const = 0;

  // Removes a category and all its views (one transaction); returns how many views went.
  // NOT_FOUND if there is no such category. Request ids recorded for it are forgotten too, so a
  // retried Teach after a forget is applied again instead of answering with deleted view ids,
  // and so is the classifier's output for it (ClassifierRecord::categories).
  virtual StatusOr<ForgottenCategory> DeleteCategory(std::string_view category) = 0;
  // Removes one view; a category left without views is removed too. NOT_FOUND if no such view.
  virtual StatusOr<DeletedView> DeleteView(std::uint64_t view_id) = 0;
  // Renames a category; if `to` exists already, the views of `from` are merged into it. NOT_FOUND
  // if `from` does not exist; INVALID_ARGUMENT if from == to.
  virtual StatusOr<RenameResult> RenameCategory(std::string_view from, std::string_view to) = 0;
  // The classifier head: replaced whole in one transaction (durable on return), read back, or
  // removed (OK when there is none).
  virtual Status SaveClassifier(const ClassifierRecord& record) = 0;
  virtual StatusOr<std::optional<ClassifierRecord>> LoadClassifier() const = 0;
  virtual Status DeleteClassifier() = 0;

  // Number of stored views per encoder fingerprint.
  virtual StatusOr<std::vector<std::pair<std::string, std::uint64_t>>> EncoderCounts() const = 0;
  virtual StatusOr<std::uint64_t> CountViews() const = 0;

  // Hands the whole memory, from one snapshot, to `sink` (categories, views in id order, request
  // ids, the classifier); stops at the sink's first error.
  virtual Status Export(MemoryExport& sink) const = 0;
  // Fills an empty memory in one transaction with what `fill` hands the sink it is given (view
  // ids kept), and records it in the change log as a re-encoding (readers load it again).
  // FAILED_PRECONDITION, with nothing written, when the memory holds views already.
  virtual Status Import(const std::function<Status(MemoryExport& sink)>& fill) = 0;

  // Writes a consistent copy of the whole memory to the file `destination` (which must not
  // exist): a snapshot of one instant, taken while writes go on. The copy is an SQLite orthonet
  // memory whatever the backend: to restore, stop the daemon and open it in place of the memory.
  // Returns its size in bytes.
  virtual StatusOr<std::uint64_t> Backup(const std::string& destination) const = 0;

  // Bytes the memory takes in its store (SQLite: the file plus its write-ahead log).
  virtual std::uint64_t StorageBytes() const = 0;
};

// Opens (and creates or migrates) the memory at `location`: a PostgreSQL connection URI
// (postgresql://user@host:port/database, or postgres://; IsPostgresLocation) or else an SQLite
// file path. Fails with FAILED_PRECONDITION, leaving the memory untouched, when it is not an
// orthonet memory, comes from a newer orthonet, or (unless options.read_only) cannot be written
// by this process; UNAVAILABLE when the PostgreSQL server cannot be reached.
StatusOr<std::unique_ptr<MemoryStore>> OpenMemoryStore(const std::string& location,
                                                       const StoreOptions& options = {});
bool IsPostgresLocation(std::string_view location);
// The location with any password taken out, for logs and replies.
std::string RedactedLocation(std::string_view location);

}  // namespace orthonet
