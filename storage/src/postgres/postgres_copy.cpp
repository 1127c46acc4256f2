#include <unistd.h>

#include <map>

#include "../change_log.h"
#include "../sqlite/sqlite_files.h"
#include "orthonet/core/status_macros.h"
#include "orthonet/storage/memory_copy.h"
#include "postgres_store.h"

// Export and Import of a whole PostgreSQL memory (memory_copy.h): rows as stored, ids kept; and
// Backup as a copy into a new SQLite file.
namespace orthonet {
namespace {

using pg::Params;
using pg::Result;

std::uint64_t U(std::int64_t v) { return static_cast<std::uint64_t>(v); }

// Writes what it is handed into the connection's open write transaction.
class PostgresImport final : public MemoryExport {
 public:
  explicit PostgresImport(pg::Connection& c) : c_(c) {}

  Status Category(const StoredCategory& c) override {
    ORTHONET_ASSIGN_OR_RETURN(Result r,
                              c_.Exec("INSERT INTO categories(name, created_at, updated_at) "
                                      "VALUES ($1, $2, $3) RETURNING id",
                                      Params().Text(c.name).Int(c.created_at).Int(c.updated_at)));
    ids_[c.name] = r.Int(0, 0);
    return Status::Ok();
  }

  Status View(const StoredView& v) override {
    auto it = ids_.find(v.category);
    if (it == ids_.end()) {
      return Internal("view " + std::to_string(v.id) + " names the category '" + v.category +
                      "' that was not copied before it");
    }
    return c_
        .Exec(
            "INSERT INTO views(id, category_id, source, encoder, descriptor, cloud_xyz, "
            "cloud_rgb, frame_id, n_points, client, request_id, created_at) "
            "VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, NULLIF($11, ''), $12)",
            Params()
                .Int(static_cast<std::int64_t>(v.id))
                .Int(it->second)
                .Text(ViewSourceName(v.source))
                .Text(v.encoder)
                .Blob(v.descriptor.data(), v.descriptor.size() * sizeof(float))
                .Blob(v.xyz.data(), v.xyz.size() * sizeof(float))
                .Blob(v.rgb.data(), v.rgb.size())
                .Text(v.frame_id)
                .Int(static_cast<std::int64_t>(v.xyz.size() / 3))
                .Text(v.client)
                .Text(v.request_id)
                .Int(v.created_at))
        .status();
  }

  Status Request(const StoredRequest& r) override {
    return c_
        .Exec(
            "INSERT INTO requests(request_id, category, created, view_ids, category_views, "
            "created_at, version) VALUES ($1, $2, $3, $4, $5, $6, 0)",
            Params()
                .Text(r.request_id)
                .Text(r.category)
                .Int(r.created)
                .Text(storage::JoinIds(r.view_ids))
                .Int(static_cast<std::int64_t>(r.category_views))
                .Int(r.created_at))
        .status();
  }

  Status Classifier(const ClassifierRecord& record) override {
    return pg::InsertClassifier(c_, record);
  }

 private:
  pg::Connection& c_;
  std::map<std::string, std::int64_t> ids_;
};

}  // namespace

Status PostgresStore::Export(MemoryExport& sink) const {
  std::lock_guard lock(mu_);
  pg::Transaction tx(*c_);
  ORTHONET_RETURN_IF_ERROR(tx.Begin("BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY"));
  ORTHONET_ASSIGN_OR_RETURN(
      Result c, c_->Exec("SELECT name, created_at, updated_at FROM categories ORDER BY id"));
  for (int i = 0; i < c.rows(); ++i) {
    ORTHONET_RETURN_IF_ERROR(sink.Category({c.Text(i, 0), c.Int(i, 1), c.Int(i, 2)}));
  }
  std::int64_t after = 0;
  for (;;) {
    ORTHONET_ASSIGN_OR_RETURN(
        Result v,
        c_->Exec("SELECT v.id, c.name, v.source, v.encoder, v.descriptor, v.cloud_xyz, "
                 "coalesce(v.cloud_rgb, ''::bytea), v.frame_id, v.client, "
                 "coalesce(v.request_id, ''), v.created_at FROM views v "
                 "JOIN categories c ON c.id = v.category_id WHERE v.id > $1 ORDER BY v.id "
                 "LIMIT 1000",
                 Params().Int(after)));
    for (int i = 0; i < v.rows(); ++i) {
      after = v.Int(i, 0);
      StoredView view{U(after),
                      v.Text(i, 1),
                      v.Text(i, 2) == "correct" ? ViewSource::kCorrect : ViewSource::kTeach,
                      v.Text(i, 3),
                      v.Floats(i, 4),
                      v.Floats(i, 5),
                      v.Bytes(i, 6),
                      v.Text(i, 7),
                      v.Text(i, 8),
                      v.Text(i, 9),
                      v.Int(i, 10)};
      ORTHONET_RETURN_IF_ERROR(sink.View(view));
    }
    if (v.rows() < 1000) break;
  }
  ORTHONET_ASSIGN_OR_RETURN(
      Result r, c_->Exec("SELECT request_id, category, created, view_ids, category_views, "
                         "created_at FROM requests ORDER BY request_id COLLATE \"C\""));
  for (int i = 0; i < r.rows(); ++i) {
    ORTHONET_RETURN_IF_ERROR(
        sink.Request({r.Text(i, 0), r.Text(i, 1), r.Int(i, 2) != 0, storage::SplitIds(r.Text(i, 3)),
                      U(r.Int(i, 4)), r.Int(i, 5)}));
  }
  ORTHONET_ASSIGN_OR_RETURN(std::optional<ClassifierRecord> head, LoadClassifierLocked());
  if (head) ORTHONET_RETURN_IF_ERROR(sink.Classifier(*head));
  return tx.Commit();
}

Status PostgresStore::Import(const std::function<Status(MemoryExport& sink)>& fill) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  pg::Transaction tx(*c_);
  ORTHONET_RETURN_IF_ERROR(BeginWrite(tx));
  ORTHONET_ASSIGN_OR_RETURN(
      Result n,
      c_->Exec("SELECT (SELECT count(*) FROM views) + (SELECT count(*) FROM categories)"));
  if (n.Int(0, 0) > 0) {
    return FailedPrecondition(shown_ +
                              " holds a memory already; a copy goes only into an empty one "
                              "(nothing was written)");
  }
  {
    PostgresImport sink(*c_);
    ORTHONET_RETURN_IF_ERROR(fill(sink));
  }
  // Explicit ids do not move the sequences: new views and categories continue after the copy.
  ORTHONET_RETURN_IF_ERROR(
      c_->ExecScript("SELECT setval(pg_get_serial_sequence('views', 'id'), "
                     "greatest((SELECT max(id) FROM views), 1)); "
                     "SELECT setval(pg_get_serial_sequence('categories', 'id'), "
                     "greatest((SELECT max(id) FROM categories), 1))",
                     "cannot move the id sequences"));
  ORTHONET_RETURN_IF_ERROR(AppendChange(ChangeKind::kReencode, "", "", {}).status());
  return tx.Commit();
}

StatusOr<std::uint64_t> PostgresStore::Backup(const std::string& destination) const {
  if (::access(destination.c_str(), F_OK) == 0) {
    return AlreadyExists(destination +
                         " exists already; choose a new name (backups never overwrite)");
  }
  StatusOr<std::unique_ptr<MemoryStore>> file = OpenMemoryStore(destination);
  if (!file.ok()) return file.status();
  StatusOr<MemoryDigest> copied = CopyMemory(*this, **file);
  file->reset();
  if (!copied.ok()) {
    for (const char* suffix : {"", "-wal", "-shm"}) ::unlink((destination + suffix).c_str());
    return copied.status();
  }
  return sqlite::FileSize(destination);
}

}  // namespace orthonet
