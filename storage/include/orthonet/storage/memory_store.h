// MemoryStore: what orthonetd needs of the place its learned memory lives — load it, append
// views, edit it, apply a request id once, notice other writers' commits, back it up. The daemon
// and the tools see only this interface; a backend (SQLite today: storage/src/sqlite/) holds the
// SQL. Every write is one transaction that is durable before the call returns: a write that
// returned OK survives a crash of the process and a power loss. Implementations are thread safe.
#pragma once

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

struct StoreOptions {
  // How long a writer waits for another process's lock before giving up.
  int busy_timeout_ms = 5000;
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
  static constexpr int kSchemaVersion = 2;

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

  // Calls fn for every stored view, in id order.
  virtual Status ForEachView(const std::function<void(LoadedView&&)>& fn) const = 0;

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
  virtual StatusOr<std::uint64_t> DeleteCategory(std::string_view category) = 0;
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

  // Change detection: a value that changes whenever another connection (another process sharing
  // the memory) commits, and that this store's own commits leave unchanged.
  virtual StatusOr<std::int64_t> DataVersion() const = 0;

  // Writes a consistent copy of the whole memory to the file `destination` (which must not
  // exist): a snapshot of one instant, taken while writes go on. The copy is an SQLite orthonet
  // memory whatever the backend: to restore, stop the daemon and open it in place of the memory.
  // Returns its size in bytes.
  virtual StatusOr<std::uint64_t> Backup(const std::string& destination) const = 0;

  // Bytes the memory takes in its store (SQLite: the file plus its write-ahead log).
  virtual std::uint64_t StorageBytes() const = 0;
};

// Opens (and creates or migrates) the memory at `location`: an SQLite file path. Fails with
// FAILED_PRECONDITION, leaving the memory untouched, when it is not an orthonet memory, comes from
// a newer orthonet, or (unless options.read_only) cannot be written by this process.
StatusOr<std::unique_ptr<MemoryStore>> OpenMemoryStore(const std::string& location,
                                                       const StoreOptions& options = {});

}  // namespace orthonet
