// SqlMemoryStore: the memory's rules written once for every SQL backend (what a Teach stores and
// answers, request-id replay, renames and merges, forgetting, the change log, the classifier
// head, export and import), over a Dialect that only runs statements. A backend derives from it
// to open its database and to add what only it does: waiting for other writers' changes, backups,
// its size on disk. One connection, serialised by a mutex. Private to storage/.
#pragma once

#include <memory>
#include <mutex>
#include <string>

#include "orthonet/storage/memory_store.h"
#include "sql_dialect.h"

namespace orthonet {

class SqlMemoryStore : public MemoryStore {
 public:
  const std::string& path() const override { return shown_; }
  int schema_version() const override { return kSchemaVersion; }
  bool read_only() const override { return read_only_; }
  Status CheckWritable() const override;

  StatusOr<InsertResult> InsertViews(std::string_view category, ViewSource source,
                                     std::string_view encoder, std::span<const NewView> views,
                                     std::string_view client, std::string_view request_id) override;
  // One snapshot transaction.
  StatusOr<std::uint64_t> ReadSnapshot(const std::function<void(LoadedView&&)>& fn) const override;
  StatusOr<std::vector<LoadedView>> LoadViews(std::span<const std::uint64_t> ids) const override;
  StatusOr<StoredViewCloud> LoadViewCloud(std::uint64_t view_id) const override;
  StatusOr<std::uint64_t> MemoryVersion() const override;
  StatusOr<std::vector<MemoryChange>> ChangesAfter(std::uint64_t version,
                                                   std::size_t limit) const override;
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

 protected:
  // `shown`: the memory's location as operators see it (no password).
  SqlMemoryStore(std::unique_ptr<sql::Dialect> dialect, std::string shown, bool read_only)
      : dialect_(std::move(dialect)), shown_(std::move(shown)), read_only_(read_only) {}

  // The connection, for a backend's own statements; hold mutex() while using it.
  sql::Dialect& dialect() const { return *dialect_; }
  std::mutex& mutex() const { return mu_; }

 private:
  // Appends the change a write made to the log, inside its transaction (one writer at a time, so
  // max + 1 is the commit order); its sequence is the new memory version.
  StatusOr<std::uint64_t> AppendChange(ChangeKind kind, std::string_view category,
                                       std::string_view target,
                                       const std::vector<std::uint64_t>& ids);
  StatusOr<std::uint64_t> VersionLocked() const;
  StatusOr<std::optional<ClassifierRecord>> LoadClassifierLocked() const;

  std::unique_ptr<sql::Dialect> dialect_;
  std::string shown_;
  bool read_only_;
  mutable std::mutex mu_;
};

namespace sql {
// The classifier head's rows (its tables must be empty), inside the caller's write transaction.
Status InsertClassifier(Dialect& d, const ClassifierRecord& record);
}  // namespace sql

}  // namespace orthonet
