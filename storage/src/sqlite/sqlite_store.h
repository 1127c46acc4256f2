// SqliteStore: the learned memory in one SQLite file, in WAL mode with synchronous=FULL (a
// commit is fsynced before the call returns). One connection, serialised by a mutex; several
// processes may share the file on one host (never over a network file system). Private to
// storage/: everyone else sees MemoryStore.
#pragma once

#include <mutex>

#include "orthonet/storage/memory_store.h"

struct sqlite3;

namespace orthonet {
namespace sqlite {
// Appends the change a write made to the log, inside its transaction (BEGIN IMMEDIATE: one
// writer at a time, so max + 1 is the commit order); returns its sequence, the new version.
StatusOr<std::uint64_t> AppendChange(sqlite3* db, ChangeKind kind, std::string_view category,
                                     std::string_view target,
                                     const std::vector<std::uint64_t>& ids);
// The classifier head's rows (the table must be empty), inside the caller's transaction.
Status InsertClassifier(sqlite3* db, const ClassifierRecord& record);
}  // namespace sqlite

class SqliteStore final : public MemoryStore {
 public:
  // See OpenMemoryStore.
  static StatusOr<std::unique_ptr<SqliteStore>> Open(const std::string& path,
                                                     const StoreOptions& options);
  ~SqliteStore() override;
  SqliteStore(const SqliteStore&) = delete;
  SqliteStore& operator=(const SqliteStore&) = delete;

  const std::string& path() const override { return path_; }
  int schema_version() const override { return schema_version_; }
  bool read_only() const override { return read_only_; }
  bool immutable() const override { return immutable_; }
  Status CheckWritable() const override;

  StatusOr<InsertResult> InsertViews(std::string_view category, ViewSource source,
                                     std::string_view encoder, std::span<const NewView> views,
                                     std::string_view client, std::string_view request_id) override;
  // One read transaction.
  StatusOr<std::uint64_t> ReadSnapshot(const std::function<void(LoadedView&&)>& fn) const override;
  StatusOr<std::vector<LoadedView>> LoadViews(std::span<const std::uint64_t> ids) const override;
  StatusOr<StoredViewCloud> LoadViewCloud(std::uint64_t view_id) const override;
  StatusOr<std::uint64_t> MemoryVersion() const override;
  StatusOr<std::vector<MemoryChange>> ChangesAfter(std::uint64_t version,
                                                   std::size_t limit) const override;
  // Looks at MemoryVersion every StoreOptions::change_poll_interval.
  StatusOr<bool> WaitForChange(std::uint64_t version,
                               std::chrono::milliseconds timeout) const override;
  StatusOr<std::uint64_t> Reencode(
      std::string_view encoder,
      const std::function<StatusOr<std::vector<float>>(const RawView&)>& encode,
      const std::function<void(std::uint64_t done, std::uint64_t total)>& progress) override;
  StatusOr<std::vector<CategoryRecord>> ListCategories() const override;
  StatusOr<std::pair<CategoryRecord, std::vector<ViewRecord>>> GetCategory(
      std::string_view category) const override;
  StatusOr<ForgottenCategory> DeleteCategory(std::string_view category) override;
  StatusOr<DeletedView> DeleteView(std::uint64_t view_id) override;
  StatusOr<RenameResult> RenameCategory(std::string_view from, std::string_view to) override;
  Status SaveClassifier(const ClassifierRecord& record) override;
  StatusOr<std::optional<ClassifierRecord>> LoadClassifier() const override;
  Status DeleteClassifier() override;
  StatusOr<std::vector<std::pair<std::string, std::uint64_t>>> EncoderCounts() const override;
  StatusOr<std::uint64_t> CountViews() const override;
  Status Export(MemoryExport& sink) const override;
  Status Import(const std::function<Status(MemoryExport& sink)>& fill) override;
  // VACUUM INTO on a separate read connection (WAL readers do not block the writer).
  StatusOr<std::uint64_t> Backup(const std::string& destination) const override;
  std::uint64_t StorageBytes() const override;

 private:
  StatusOr<std::optional<ClassifierRecord>> LoadClassifierLocked() const;
  SqliteStore(std::string path, std::string open_name, sqlite3* db, bool read_only)
      : path_(std::move(path)), open_name_(std::move(open_name)), db_(db), read_only_(read_only) {}
  // One SQLite connection to `name` (the path, or a file: URI for it) with this class's settings.
  static StatusOr<std::unique_ptr<SqliteStore>> Connect(const std::string& path,
                                                        const std::string& name, int flags,
                                                        bool read_only,
                                                        const StoreOptions& options);
  static StatusOr<std::unique_ptr<SqliteStore>> OpenReadOnly(const std::string& path,
                                                             const StoreOptions& options);

  std::string path_;
  // What sqlite3_open_v2 was given: the path, or a file: URI for it (read-only mode).
  std::string open_name_;
  sqlite3* db_;
  bool read_only_ = false;
  bool immutable_ = false;
  int schema_version_ = 0;
  std::chrono::milliseconds poll_{100};
  mutable std::mutex mu_;
};

}  // namespace orthonet
