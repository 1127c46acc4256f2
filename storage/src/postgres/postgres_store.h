// PostgresStore: the learned memory in a PostgreSQL database, shared by every orthonetd of a
// fleet. Writes are serialised fleet-wide by one transaction-scoped advisory lock, so the change
// log's sequence is gapless and in commit order; a commit returns after PostgreSQL made it
// durable (synchronous_commit = on, the session's setting). Each write also NOTIFYs
// `orthonet_changes`, which WaitForChange LISTENs to on a second connection. A lost connection is
// reset at the next call; while the server is away every call fails fast with UNAVAILABLE.
// Private to storage/: everyone else sees MemoryStore.
#pragma once

#include <mutex>

#include "orthonet/storage/memory_store.h"
#include "pg_connection.h"

namespace orthonet {
namespace pg {
// The classifier head's rows (the table must be empty), inside the caller's transaction.
Status InsertClassifier(Connection& c, const ClassifierRecord& record);
}  // namespace pg

class PostgresStore final : public MemoryStore {
 public:
  // See OpenMemoryStore.
  static StatusOr<std::unique_ptr<PostgresStore>> Open(const std::string& uri,
                                                       const StoreOptions& options);

  const std::string& path() const override { return shown_; }
  int schema_version() const override { return kSchemaVersion; }
  bool read_only() const override { return read_only_; }
  bool immutable() const override { return false; }
  Status CheckWritable() const override;

  StatusOr<InsertResult> InsertViews(std::string_view category, ViewSource source,
                                     std::string_view encoder, std::span<const NewView> views,
                                     std::string_view client, std::string_view request_id) override;
  StatusOr<std::uint64_t> ReadSnapshot(const std::function<void(LoadedView&&)>& fn) const override;
  StatusOr<std::vector<LoadedView>> LoadViews(std::span<const std::uint64_t> ids) const override;
  StatusOr<StoredViewCloud> LoadViewCloud(std::uint64_t view_id) const override;
  StatusOr<std::uint64_t> MemoryVersion() const override;
  StatusOr<std::vector<MemoryChange>> ChangesAfter(std::uint64_t version,
                                                   std::size_t limit) const override;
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
  // An SQLite file, through CopyMemory.
  StatusOr<std::uint64_t> Backup(const std::string& destination) const override;
  // pg_database_size of the memory's database.
  std::uint64_t StorageBytes() const override;

  // The advisory lock key every orthonet write holds ("orthonet" in ASCII).
  static constexpr std::int64_t kWriteLock = 0x6f7274686f6e6574;

 private:
  PostgresStore(std::string uri, std::string shown, std::unique_ptr<pg::Connection> c,
                bool read_only)
      : uri_(std::move(uri)), shown_(std::move(shown)), c_(std::move(c)), read_only_(read_only) {}
  // BEGIN and the fleet's write lock.
  Status BeginWrite(pg::Transaction& tx);
  // The change a write made, appended in its transaction (with its NOTIFY); the new version.
  StatusOr<std::uint64_t> AppendChange(ChangeKind kind, std::string_view category,
                                       std::string_view target,
                                       const std::vector<std::uint64_t>& ids);
  StatusOr<std::optional<ClassifierRecord>> LoadClassifierLocked() const;

  std::string uri_;
  std::string shown_;
  std::unique_ptr<pg::Connection> c_;
  bool read_only_;
  mutable std::mutex mu_;
  // WaitForChange's own connection, LISTENing (opened at its first call).
  mutable std::mutex listen_mu_;
  mutable std::unique_ptr<pg::Connection> listener_;
};

}  // namespace orthonet
