#include "sql_memory_store.h"

#include <ctime>

#include "../change_log.h"
#include "../store_rules.h"
#include "orthonet/core/status_macros.h"

// The memory's writes: each one transaction under the connection's mutex, with its change
// appended to the log before the commit.
namespace orthonet {
namespace {

using sql::Params;
using sql::Rows;
using sql::TransactionKind;
using storage::JoinIds;

std::int64_t Now() { return static_cast<std::int64_t>(std::time(nullptr)); }

}  // namespace

Status SqlMemoryStore::CheckWritable() const {
  if (!read_only_) return Status::Ok();
  return FailedPrecondition(
      "this memory is read-only (orthonetd runs with read_only = true on " + shown_ +
      "): it recognises but does not learn; restart orthonetd without read_only, on a memory it "
      "may write, to teach, correct or change it");
}

StatusOr<std::uint64_t> SqlMemoryStore::AppendChange(ChangeKind kind, std::string_view category,
                                                     std::string_view target,
                                                     const std::vector<std::uint64_t>& ids) {
  ORTHONET_ASSIGN_OR_RETURN(
      Rows r, dialect_->Run("INSERT INTO changes(seq, kind, category, target, view_ids, "
                            "created_at) VALUES ((SELECT coalesce(max(seq), 0) + 1 FROM changes), "
                            "?, ?, ?, ?, ?) RETURNING seq",
                            Params()
                                .Text(ChangeKindName(kind))
                                .Text(category)
                                .Text(target)
                                .Text(JoinIds(ids))
                                .Int(Now()),
                            "cannot record the change"));
  const std::uint64_t seq = r.Count(0, 0);
  ORTHONET_RETURN_IF_ERROR(dialect_->ChangeAppended(seq));
  return seq;
}

StatusOr<InsertResult> SqlMemoryStore::InsertViews(std::string_view category, ViewSource source,
                                                   std::string_view encoder,
                                                   std::span<const NewView> views,
                                                   std::string_view client,
                                                   std::string_view request_id) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  sql::Dialect& d = *dialect_;
  sql::Transaction tx(d);
  ORTHONET_RETURN_IF_ERROR(tx.Begin(TransactionKind::kWrite));
  if (!request_id.empty()) {
    ORTHONET_ASSIGN_OR_RETURN(Rows r,
                              d.Run("SELECT category, created, view_ids, category_views, version "
                                    "FROM requests WHERE request_id = ?",
                                    Params().Text(request_id), "cannot look up the request id"));
    if (!r.empty()) {
      return ReplayRequest({.category = r.Text(0, 0),
                            .created = r.Int(0, 1) != 0,
                            .view_ids = r.Text(0, 2),
                            .category_views = r.Count(0, 3),
                            .version = r.Count(0, 4)},
                           request_id, category);
    }
  }
  const std::int64_t now = Now();
  InsertResult result;
  result.category = std::string(category);
  ORTHONET_ASSIGN_OR_RETURN(Rows f, d.Run("SELECT id FROM categories WHERE name = ?",
                                          Params().Text(category), "cannot look up the category"));
  if (f.empty()) {
    ORTHONET_ASSIGN_OR_RETURN(
        f, d.Run("INSERT INTO categories(name, created_at, updated_at) "
                 "VALUES (?, ?, ?) RETURNING id",
                 Params().Text(category).Int(now).Int(now), "cannot create category"));
    result.created = true;
  }
  const std::int64_t category_id = f.Int(0, 0);
  for (const NewView& v : views) {
    ORTHONET_ASSIGN_OR_RETURN(
        Rows r, d.Run("INSERT INTO views(category_id, source, encoder, descriptor, cloud_xyz, "
                      "cloud_rgb, frame_id, n_points, client, request_id, created_at, "
                      "object_name) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, NULLIF(?, ''), ?, ?) "
                      "RETURNING id",
                      Params()
                          .Int(category_id)
                          .Text(ViewSourceName(source))
                          .Text(encoder)
                          .Blob(v.descriptor)
                          .Blob(v.xyz)
                          .Blob(v.rgb)
                          .Text(v.frame_id)
                          .Unsigned(v.xyz.size() / 3)
                          .Text(client)
                          .Text(request_id)
                          .Int(now)
                          .Text(v.object),
                      "cannot store view"));
    result.view_ids.push_back(r.Count(0, 0));
  }
  ORTHONET_RETURN_IF_ERROR(d.Run("UPDATE categories SET updated_at = ? WHERE id = ?",
                                 Params().Int(now).Int(category_id), "cannot update category")
                               .status());
  ORTHONET_ASSIGN_OR_RETURN(Rows n, d.Run("SELECT count(*) FROM views WHERE category_id = ?",
                                          Params().Int(category_id), "cannot count views"));
  result.category_views = n.Count(0, 0);
  ORTHONET_ASSIGN_OR_RETURN(result.version,
                            AppendChange(ChangeKind::kViews, category, "", result.view_ids));
  if (!request_id.empty()) {
    ORTHONET_RETURN_IF_ERROR(
        d.Run("INSERT INTO requests(request_id, category, created, view_ids, category_views, "
              "created_at, version) VALUES (?, ?, ?, ?, ?, ?, ?)",
              Params()
                  .Text(request_id)
                  .Text(category)
                  .Int(result.created)
                  .Text(JoinIds(result.view_ids))
                  .Unsigned(result.category_views)
                  .Int(now)
                  .Unsigned(result.version),
              "cannot record request id")
            .status());
  }
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return result;
}

StatusOr<std::uint64_t> SqlMemoryStore::Reencode(
    std::string_view encoder,
    const std::function<StatusOr<std::vector<float>>(const RawView&)>& encode,
    const std::function<void(std::uint64_t, std::uint64_t)>& progress) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  sql::Dialect& d = *dialect_;
  sql::Transaction tx(d);
  ORTHONET_RETURN_IF_ERROR(tx.Begin(TransactionKind::kWrite));
  ORTHONET_ASSIGN_OR_RETURN(Rows n, d.Run("SELECT count(*) FROM views", {}, "cannot count views"));
  const std::uint64_t total = n.Count(0, 0);
  std::uint64_t done = 0;
  // Pages of views in id order: the raw clouds of a large memory never sit in RAM at once.
  constexpr std::int64_t kPage = 500;
  std::int64_t after = 0;
  // The page is read whole before its updates run on the same connection.
  for (;;) {
    std::vector<RawView> page;
    ORTHONET_RETURN_IF_ERROR(
        d.Each("SELECT id, cloud_xyz, cloud_rgb, frame_id FROM views "
               "WHERE id > ? ORDER BY id LIMIT ?",
               Params().Int(after).Int(kPage), "cannot read views",
               [&](const sql::Row& row) {
                 page.push_back(RawView{row.Count(0), row.Floats(1), row.Bytes(2), row.Text(3)});
                 return Status::Ok();
               })
            .status());
    for (const RawView& raw : page) {
      after = static_cast<std::int64_t>(raw.id);
      StatusOr<std::vector<float>> descriptor = encode(raw);
      if (!descriptor.ok()) {
        return Status(descriptor.status().code(),
                      "view " + std::to_string(raw.id) + ": " + descriptor.status().message());
      }
      ORTHONET_RETURN_IF_ERROR(d.Run("UPDATE views SET descriptor = ?, encoder = ? WHERE id = ?",
                                     Params().Blob(*descriptor).Text(encoder).Int(after),
                                     "cannot update view")
                                   .status());
      ++done;
      if (progress) progress(done, total);
    }
    if (page.size() < static_cast<std::size_t>(kPage)) break;
  }
  ORTHONET_RETURN_IF_ERROR(AppendChange(ChangeKind::kReencode, "", "", {}).status());
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return done;
}

StatusOr<ForgottenCategory> SqlMemoryStore::DeleteCategory(std::string_view category) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  sql::Dialect& d = *dialect_;
  sql::Transaction tx(d);
  ORTHONET_RETURN_IF_ERROR(tx.Begin(TransactionKind::kWrite));
  ORTHONET_ASSIGN_OR_RETURN(Rows f, d.Run("SELECT id FROM categories WHERE name = ?",
                                          Params().Text(category), "cannot look up the category"));
  if (f.empty()) return NoSuchCategory(category, "nothing was removed");
  const std::int64_t id = f.Int(0, 0);
  ORTHONET_ASSIGN_OR_RETURN(Rows gone, d.Run("DELETE FROM views WHERE category_id = ?",
                                             Params().Int(id), "cannot remove views"));
  ForgottenCategory result{gone.changed(), 0};
  ORTHONET_RETURN_IF_ERROR(
      d.Run("DELETE FROM categories WHERE id = ?", Params().Int(id), "cannot remove category")
          .status());
  ORTHONET_RETURN_IF_ERROR(d.Run("DELETE FROM requests WHERE category = ?", Params().Text(category),
                                 "cannot remove requests")
                               .status());
  ORTHONET_RETURN_IF_ERROR(d.Run("UPDATE classifier_outputs SET category = '' WHERE category = ?",
                                 Params().Text(category), "cannot update the classifier's outputs")
                               .status());
  ORTHONET_ASSIGN_OR_RETURN(result.version,
                            AppendChange(ChangeKind::kForgetCategory, category, "", {}));
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return result;
}

StatusOr<DeletedView> SqlMemoryStore::DeleteView(std::uint64_t view_id) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  sql::Dialect& d = *dialect_;
  sql::Transaction tx(d);
  ORTHONET_RETURN_IF_ERROR(tx.Begin(TransactionKind::kWrite));
  ORTHONET_ASSIGN_OR_RETURN(Rows f, d.Run("SELECT c.id, c.name FROM views v JOIN categories c "
                                          "ON c.id = v.category_id WHERE v.id = ?",
                                          Params().Unsigned(view_id), "cannot look up the view"));
  if (f.empty()) return NoSuchView(view_id);
  const std::int64_t category_id = f.Int(0, 0);
  DeletedView result{f.Text(0, 1), 0, 0};
  ORTHONET_RETURN_IF_ERROR(
      d.Run("DELETE FROM views WHERE id = ?", Params().Unsigned(view_id), "cannot remove view")
          .status());
  ORTHONET_ASSIGN_OR_RETURN(Rows n, d.Run("SELECT count(*) FROM views WHERE category_id = ?",
                                          Params().Int(category_id), "cannot count views"));
  result.category_views = n.Count(0, 0);
  // A category goes with its last view.
  ORTHONET_RETURN_IF_ERROR(
      (result.category_views == 0
           ? d.Run("DELETE FROM categories WHERE id = ?", Params().Int(category_id),
                   "cannot remove category")
           : d.Run("UPDATE categories SET updated_at = ? WHERE id = ?",
                   Params().Int(Now()).Int(category_id), "cannot update category"))
          .status());
  ORTHONET_ASSIGN_OR_RETURN(result.version,
                            AppendChange(ChangeKind::kDeleteView, result.category, "", {view_id}));
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return result;
}

StatusOr<RenameResult> SqlMemoryStore::RenameCategory(std::string_view from, std::string_view to) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  ORTHONET_RETURN_IF_ERROR(CheckRename(from, to));
  std::lock_guard lock(mu_);
  sql::Dialect& d = *dialect_;
  sql::Transaction tx(d);
  ORTHONET_RETURN_IF_ERROR(tx.Begin(TransactionKind::kWrite));
  ORTHONET_ASSIGN_OR_RETURN(Rows f, d.Run("SELECT id FROM categories WHERE name = ?",
                                          Params().Text(from), "cannot look up the category"));
  if (f.empty()) return NoSuchCategory(from, "nothing was renamed");
  const std::int64_t from_id = f.Int(0, 0);
  RenameResult result;
  ORTHONET_ASSIGN_OR_RETURN(Rows t, d.Run("SELECT id FROM categories WHERE name = ?",
                                          Params().Text(to), "cannot look up the category"));
  std::int64_t to_id = from_id;
  if (!t.empty()) {
    // The target exists: its views are joined by the source's, and the source goes.
    to_id = t.Int(0, 0);
    result.merged = true;
    ORTHONET_ASSIGN_OR_RETURN(Rows moved,
                              d.Run("UPDATE views SET category_id = ? WHERE category_id = ?",
                                    Params().Int(to_id).Int(from_id), "cannot move views"));
    result.moved_views = moved.changed();
    ORTHONET_RETURN_IF_ERROR(
        d.Run("DELETE FROM categories WHERE id = ?", Params().Int(from_id), "cannot merge category")
            .status());
  } else {
    ORTHONET_RETURN_IF_ERROR(d.Run("UPDATE categories SET name = ? WHERE id = ?",
                                   Params().Text(to).Int(from_id), "cannot rename category")
                                 .status());
  }
  ORTHONET_RETURN_IF_ERROR(d.Run("UPDATE categories SET updated_at = ? WHERE id = ?",
                                 Params().Int(Now()).Int(to_id), "cannot update category")
                               .status());
  ORTHONET_RETURN_IF_ERROR(d.Run("UPDATE requests SET category = ? WHERE category = ?",
                                 Params().Text(to).Text(from), "cannot update requests")
                               .status());
  ORTHONET_RETURN_IF_ERROR(d.Run("UPDATE classifier_outputs SET category = ? WHERE category = ?",
                                 Params().Text(to).Text(from),
                                 "cannot update the classifier's outputs")
                               .status());
  ORTHONET_ASSIGN_OR_RETURN(Rows n, d.Run("SELECT count(*) FROM views WHERE category_id = ?",
                                          Params().Int(to_id), "cannot count views"));
  result.category_views = n.Count(0, 0);
  if (!result.merged) result.moved_views = result.category_views;
  ORTHONET_ASSIGN_OR_RETURN(result.version,
                            AppendChange(ChangeKind::kRenameCategory, from, to, {}));
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return result;
}

Status sql::InsertClassifier(Dialect& d, const ClassifierRecord& record) {
  ORTHONET_RETURN_IF_ERROR(
      d.Run("INSERT INTO classifier(id, encoder, views, last_view_id, weights, report, "
            "trained_at) VALUES (1, ?, ?, ?, ?, ?, ?)",
            Params()
                .Text(record.encoder)
                .Unsigned(record.views)
                .Unsigned(record.last_view_id)
                .Blob(record.weights.data(), record.weights.size())
                .Text(record.report)
                .Int(record.trained_at),
            "cannot store the classifier")
          .status());
  for (std::size_t i = 0; i < record.categories.size(); ++i) {
    ORTHONET_RETURN_IF_ERROR(d.Run("INSERT INTO classifier_outputs(output, category) VALUES (?, ?)",
                                   Params().Unsigned(i).Text(record.categories[i]),
                                   "cannot store the classifier's outputs")
                                 .status());
  }
  return Status::Ok();
}

Status SqlMemoryStore::SaveClassifier(const ClassifierRecord& record) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  sql::Transaction tx(*dialect_);
  ORTHONET_RETURN_IF_ERROR(tx.Begin(TransactionKind::kWrite));
  // The head's row and its outputs are replaced together.
  ORTHONET_RETURN_IF_ERROR(dialect_->Script(
      "DELETE FROM classifier; DELETE FROM classifier_outputs", "cannot replace the classifier"));
  ORTHONET_RETURN_IF_ERROR(sql::InsertClassifier(*dialect_, record));
  ORTHONET_RETURN_IF_ERROR(AppendChange(ChangeKind::kClassifier, "", "", {}).status());
  return tx.Commit();
}

Status SqlMemoryStore::DeleteClassifier() {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  sql::Transaction tx(*dialect_);
  ORTHONET_RETURN_IF_ERROR(tx.Begin(TransactionKind::kWrite));
  ORTHONET_RETURN_IF_ERROR(dialect_->Script(
      "DELETE FROM classifier; DELETE FROM classifier_outputs", "cannot remove the classifier"));
  ORTHONET_RETURN_IF_ERROR(AppendChange(ChangeKind::kClassifier, "", "", {}).status());
  return tx.Commit();
}

}  // namespace orthonet
