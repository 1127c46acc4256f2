#include <sqlite3.h>

#include <map>

#include "../change_log.h"
#include "orthonet/core/status_macros.h"
#include "sqlite_statement.h"
#include "sqlite_store.h"

// Export and Import of a whole SQLite memory (memory_copy.h): rows as stored, ids kept.
namespace orthonet {
namespace {

using sqlite::Stmt;

// Writes what it is handed into the connection's open write transaction.
class SqliteImport final : public MemoryExport {
 public:
  explicit SqliteImport(sqlite3* db) : db_(db) {}

  Status Category(const StoredCategory& c) override {
    Stmt q(db_, "INSERT INTO categories(name, created_at, updated_at) VALUES (?, ?, ?)");
    if (q.Bind(1, c.name).Bind(2, c.created_at).Bind(3, c.updated_at).Step() != SQLITE_DONE) {
      return sqlite::ErrorStatus(db_, "cannot copy category '" + c.name + "'");
    }
    ids_[c.name] = sqlite3_last_insert_rowid(db_);
    return Status::Ok();
  }

  Status View(const StoredView& v) override {
    auto it = ids_.find(v.category);
    if (it == ids_.end()) {
      return Internal("view " + std::to_string(v.id) + " names the category '" + v.category +
                      "' that was not copied before it");
    }
    insert_.Reset();
    insert_.Bind(1, static_cast<std::int64_t>(v.id))
        .Bind(2, it->second)
        .Bind(3, ViewSourceName(v.source))
        .Bind(4, v.encoder)
        .BindBlob(5, v.descriptor.data(), v.descriptor.size() * sizeof(float))
        .BindBlob(6, v.xyz.data(), v.xyz.size() * sizeof(float))
        .BindBlob(7, v.rgb.data(), v.rgb.size())
        .Bind(8, v.frame_id)
        .Bind(9, static_cast<std::int64_t>(v.xyz.size() / 3))
        .Bind(10, v.client)
        .Bind(11, v.request_id)
        .Bind(12, v.created_at);
    if (insert_.Step() != SQLITE_DONE) {
      return sqlite::ErrorStatus(db_, "cannot copy view " + std::to_string(v.id));
    }
    return Status::Ok();
  }

  Status Request(const StoredRequest& r) override {
    Stmt q(db_,
           "INSERT INTO requests(request_id, category, created, view_ids, category_views, "
           "created_at, version) VALUES (?, ?, ?, ?, ?, ?, 0)");
    q.Bind(1, r.request_id)
        .Bind(2, r.category)
        .Bind(3, std::int64_t{r.created})
        .Bind(4, storage::JoinIds(r.view_ids))
        .Bind(5, static_cast<std::int64_t>(r.category_views))
        .Bind(6, r.created_at);
    if (q.Step() != SQLITE_DONE) return sqlite::ErrorStatus(db_, "cannot copy a request id");
    return Status::Ok();
  }

  Status Classifier(const ClassifierRecord& record) override {
    return sqlite::InsertClassifier(db_, record);
  }

 private:
  sqlite3* db_;
  std::map<std::string, std::int64_t> ids_;
  Stmt insert_{db_,
               "INSERT INTO views(id, category_id, source, encoder, descriptor, cloud_xyz, "
               "cloud_rgb, frame_id, n_points, client, request_id, created_at) "
               "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)"};
};

}  // namespace

Status SqliteStore::Export(MemoryExport& sink) const {
  std::lock_guard lock(mu_);
  sqlite::ReadTransaction read(db_);
  ORTHONET_RETURN_IF_ERROR(read.Begin());
  int rc;
  Stmt c(db_, "SELECT name, created_at, updated_at FROM categories ORDER BY id");
  while ((rc = c.Step()) == SQLITE_ROW) {
    ORTHONET_RETURN_IF_ERROR(sink.Category({c.Text(0), c.Int(1), c.Int(2)}));
  }
  if (rc != SQLITE_DONE) return c.Error("cannot read categories");
  Stmt v(db_,
         "SELECT v.id, c.name, v.source, v.encoder, v.descriptor, v.cloud_xyz, v.cloud_rgb, "
         "v.frame_id, v.client, coalesce(v.request_id, ''), v.created_at FROM views v "
         "JOIN categories c ON c.id = v.category_id ORDER BY v.id");
  while ((rc = v.Step()) == SQLITE_ROW) {
    StoredView view{static_cast<std::uint64_t>(v.Int(0)),
                    v.Text(1),
                    v.Text(2) == "correct" ? ViewSource::kCorrect : ViewSource::kTeach,
                    v.Text(3),
                    v.Floats(4),
                    v.Floats(5),
                    v.Bytes(6),
                    v.Text(7),
                    v.Text(8),
                    v.Text(9),
                    v.Int(10)};
    ORTHONET_RETURN_IF_ERROR(sink.View(view));
  }
  if (rc != SQLITE_DONE) return v.Error("cannot read views");
  Stmt r(db_,
         "SELECT request_id, category, created, view_ids, category_views, created_at "
         "FROM requests ORDER BY request_id");
  while ((rc = r.Step()) == SQLITE_ROW) {
    ORTHONET_RETURN_IF_ERROR(
        sink.Request({r.Text(0), r.Text(1), r.Int(2) != 0, storage::SplitIds(r.Text(3)),
                      static_cast<std::uint64_t>(r.Int(4)), r.Int(5)}));
  }
  if (rc != SQLITE_DONE) return r.Error("cannot read request ids");
  ORTHONET_ASSIGN_OR_RETURN(std::optional<ClassifierRecord> head, LoadClassifierLocked());
  if (head) ORTHONET_RETURN_IF_ERROR(sink.Classifier(*head));
  return Status::Ok();
}

Status SqliteStore::Import(const std::function<Status(MemoryExport& sink)>& fill) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  sqlite::Transaction tx(db_);
  ORTHONET_RETURN_IF_ERROR(tx.Begin());
  Stmt n(db_, "SELECT (SELECT count(*) FROM views) + (SELECT count(*) FROM categories)");
  if (n.Step() != SQLITE_ROW) return n.Error("cannot count views");
  if (n.Int(0) > 0) {
    return FailedPrecondition(path_ +
                              " holds a memory already; a copy goes only into an empty one "
                              "(nothing was written)");
  }
  {
    SqliteImport sink(db_);
    ORTHONET_RETURN_IF_ERROR(fill(sink));
  }
  ORTHONET_RETURN_IF_ERROR(sqlite::AppendChange(db_, ChangeKind::kReencode, "", "", {}).status());
  return tx.Commit();
}

}  // namespace orthonet
