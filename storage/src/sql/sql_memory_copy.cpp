#include <algorithm>
#include <map>

#include "../change_log.h"
#include "orthonet/core/status_macros.h"
#include "sql_memory_store.h"

// Export and Import of a whole memory (memory_copy.h): rows as stored, ids kept.
namespace orthonet {
namespace {

using sql::Params;
using sql::Rows;

// Writes what it is handed into the connection's open write transaction.
class SqlImport final : public MemoryExport {
 public:
  explicit SqlImport(sql::Dialect& d) : d_(d) {}

  Status Category(const StoredCategory& c) override {
    ORTHONET_ASSIGN_OR_RETURN(
        Rows r, d_.Run("INSERT INTO categories(name, created_at, updated_at) VALUES (?, ?, ?) "
                       "RETURNING id",
                       Params().Text(c.name).Int(c.created_at).Int(c.updated_at),
                       "cannot copy category '" + c.name + "'"));
    ids_[c.name] = r.Int(0, 0);
    return Status::Ok();
  }

  Status View(const StoredView& v) override {
    auto it = ids_.find(v.category);
    if (it == ids_.end()) {
      return Internal("view " + std::to_string(v.id) + " names the category '" + v.category +
                      "' that was not copied before it");
    }
    return d_
        .Run(
            "INSERT INTO views(id, category_id, source, encoder, descriptor, cloud_xyz, "
            "cloud_rgb, frame_id, n_points, client, request_id, created_at, object_name) "
            "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, NULLIF(?, ''), ?, ?)",
            Params()
                .Unsigned(v.id)
                .Int(it->second)
                .Text(ViewSourceName(v.source))
                .Text(v.encoder)
                .Blob(v.descriptor)
                .Blob(v.xyz)
                .Blob(v.rgb)
                .Text(v.frame_id)
                .Unsigned(v.xyz.size() / 3)
                .Text(v.client)
                .Text(v.request_id)
                .Int(v.created_at)
                .Text(v.object),
            "cannot copy view " + std::to_string(v.id))
        .status();
  }

  Status Request(const StoredRequest& r) override {
    return d_
        .Run(
            "INSERT INTO requests(request_id, category, created, view_ids, category_views, "
            "created_at, version) VALUES (?, ?, ?, ?, ?, ?, 0)",
            Params()
                .Text(r.request_id)
                .Text(r.category)
                .Int(r.created)
                .Text(storage::JoinIds(r.view_ids))
                .Unsigned(r.category_views)
                .Int(r.created_at),
            "cannot copy a request id")
        .status();
  }

  Status Classifier(const ClassifierRecord& record) override {
    return sql::InsertClassifier(d_, record);
  }

 private:
  sql::Dialect& d_;
  std::map<std::string, std::int64_t> ids_;
};

}  // namespace

Status SqlMemoryStore::Export(MemoryExport& sink) const {
  std::lock_guard lock(mu_);
  sql::Dialect& d = *dialect_;
  sql::Transaction read(d);
  ORTHONET_RETURN_IF_ERROR(read.Begin(sql::TransactionKind::kSnapshot));
  ORTHONET_ASSIGN_OR_RETURN(
      Rows c, d.Run("SELECT name, created_at, updated_at FROM categories ORDER BY id", {},
                    "cannot read categories"));
  for (int i = 0; i < c.size(); ++i) {
    ORTHONET_RETURN_IF_ERROR(sink.Category({c.Text(i, 0), c.Int(i, 1), c.Int(i, 2)}));
  }
  constexpr std::int64_t kPage = 1000;
  std::int64_t after = 0;
  for (;;) {
    ORTHONET_ASSIGN_OR_RETURN(
        const std::size_t n,
        d.Each("SELECT v.id, c.name, v.source, v.encoder, v.descriptor, v.cloud_xyz, "
               "v.cloud_rgb, v.frame_id, v.client, coalesce(v.request_id, ''), "
               "v.created_at, v.object_name FROM views v "
               "JOIN categories c ON c.id = v.category_id "
               "WHERE v.id > ? ORDER BY v.id LIMIT ?",
               Params().Int(after).Int(kPage), "cannot read views", [&](const sql::Row& v) {
                 after = v.Int(0);
                 return sink.View(
                     StoredView{v.Count(0), v.Text(1),
                                v.Text(2) == "correct" ? ViewSource::kCorrect : ViewSource::kTeach,
                                v.Text(3), v.Floats(4), v.Floats(5), v.Bytes(6), v.Text(7),
                                v.Text(8), v.Text(9), v.Int(10), v.Text(11)});
               }));
    if (n < static_cast<std::size_t>(kPage)) break;
  }
  ORTHONET_ASSIGN_OR_RETURN(
      Rows r, d.Run("SELECT request_id, category, created, view_ids, category_views, created_at "
                    "FROM requests",
                    {}, "cannot read request ids"));
  std::vector<StoredRequest> requests;
  for (int i = 0; i < r.size(); ++i) {
    requests.push_back({r.Text(i, 0), r.Text(i, 1), r.Int(i, 2) != 0,
                        storage::SplitIds(r.Text(i, 3)), r.Count(i, 4), r.Int(i, 5)});
  }
  // Byte order, whatever the database's collation.
  std::sort(requests.begin(), requests.end(),
            [](auto& a, auto& b) { return a.request_id < b.request_id; });
  for (const StoredRequest& request : requests) ORTHONET_RETURN_IF_ERROR(sink.Request(request));
  ORTHONET_ASSIGN_OR_RETURN(std::optional<ClassifierRecord> head, LoadClassifierLocked());
  if (head) ORTHONET_RETURN_IF_ERROR(sink.Classifier(*head));
  return read.Commit();
}

Status SqlMemoryStore::Import(const std::function<Status(MemoryExport& sink)>& fill) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  sql::Dialect& d = *dialect_;
  sql::Transaction tx(d);
  ORTHONET_RETURN_IF_ERROR(tx.Begin(sql::TransactionKind::kWrite));
  ORTHONET_ASSIGN_OR_RETURN(
      Rows n, d.Run("SELECT (SELECT count(*) FROM views) + (SELECT count(*) FROM categories)", {},
                    "cannot count views"));
  if (n.Int(0, 0) > 0) {
    return FailedPrecondition(shown_ +
                              " holds a memory already; a copy goes only into an empty one "
                              "(nothing was written)");
  }
  {
    SqlImport sink(d);
    ORTHONET_RETURN_IF_ERROR(fill(sink));
  }
  ORTHONET_RETURN_IF_ERROR(d.IdsImported());
  // Readers load the whole memory again, as after a re-encoding.
  ORTHONET_RETURN_IF_ERROR(AppendChange(ChangeKind::kReencode, "", "", {}).status());
  return tx.Commit();
}

}  // namespace orthonet
