#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <ctime>
#include <sstream>
#include <thread>

#include "../change_log.h"
#include "../store_rules.h"
#include "orthonet/core/status_macros.h"
#include "sqlite_files.h"
#include "sqlite_statement.h"
#include "sqlite_store.h"

// The memory's operations on SQLite: each write one transaction under the connection's mutex.
namespace orthonet {
namespace {

using sqlite::Stmt;
using sqlite::Transaction;
using storage::JoinIds;
using storage::SplitIds;

}  // namespace

StatusOr<InsertResult> SqliteStore::InsertViews(std::string_view category, ViewSource source,
                                                std::string_view encoder,
                                                std::span<const NewView> views,
                                                std::string_view client,
                                                std::string_view request_id) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  Transaction tx(db_);
  ORTHONET_RETURN_IF_ERROR(tx.Begin());

  if (!request_id.empty()) {
    Stmt r(db_,
           "SELECT category, created, view_ids, category_views, version FROM requests "
           "WHERE request_id = ?");
    if (r.Bind(1, request_id).Step() == SQLITE_ROW) {
      return ReplayRequest({.category = r.Text(0),
                            .created = r.Int(1) != 0,
                            .view_ids = r.Text(2),
                            .category_views = static_cast<std::uint64_t>(r.Int(3)),
                            .version = static_cast<std::uint64_t>(r.Int(4))},
                           request_id, category);
    }
  }

  const std::int64_t now = static_cast<std::int64_t>(std::time(nullptr));
  InsertResult result;
  result.category = std::string(category);
  std::int64_t category_id = 0;
  {
    Stmt f(db_, "SELECT id FROM categories WHERE name = ?");
    if (f.Bind(1, category).Step() == SQLITE_ROW) {
      category_id = f.Int(0);
    } else {
      Stmt c(db_, "INSERT INTO categories(name, created_at, updated_at) VALUES (?, ?, ?)");
      if (c.Bind(1, category).Bind(2, now).Bind(3, now).Step() != SQLITE_DONE) {
        return sqlite::ErrorStatus(db_, "cannot create category");
      }
      category_id = sqlite3_last_insert_rowid(db_);
      result.created = true;
    }
  }
  Stmt ins(db_,
           "INSERT INTO views(category_id, source, encoder, descriptor, cloud_xyz, cloud_rgb, "
           "frame_id, n_points, client, request_id, created_at) "
           "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  if (!ins.prepared()) return ins.Error("cannot prepare view insert");
  for (const NewView& v : views) {
    ins.Reset();
    ins.Bind(1, category_id)
        .Bind(2, ViewSourceName(source))
        .Bind(3, encoder)
        .BindBlob(4, v.descriptor.data(), v.descriptor.size() * sizeof(float))
        .BindBlob(5, v.xyz.data(), v.xyz.size() * sizeof(float))
        .BindBlob(6, v.rgb.data(), v.rgb.size())
        .Bind(7, v.frame_id)
        .Bind(8, static_cast<std::int64_t>(v.xyz.size() / 3))
        .Bind(9, client)
        .Bind(10, request_id)
        .Bind(11, now);
    if (ins.Step() != SQLITE_DONE) return sqlite::ErrorStatus(db_, "cannot store view");
    result.view_ids.push_back(static_cast<std::uint64_t>(sqlite3_last_insert_rowid(db_)));
  }
  {
    Stmt u(db_, "UPDATE categories SET updated_at = ? WHERE id = ?");
    if (u.Bind(1, now).Bind(2, category_id).Step() != SQLITE_DONE) {
      return sqlite::ErrorStatus(db_, "cannot update category");
    }
    Stmt n(db_, "SELECT count(*) FROM views WHERE category_id = ?");
    n.Bind(1, category_id).Step();
    result.category_views = static_cast<std::uint64_t>(n.Int(0));
  }
  ORTHONET_ASSIGN_OR_RETURN(
      result.version, sqlite::AppendChange(db_, ChangeKind::kViews, category, "", result.view_ids));
  if (!request_id.empty()) {
    Stmt r(db_,
           "INSERT INTO requests(request_id, category, created, view_ids, category_views, "
           "created_at, version) VALUES (?, ?, ?, ?, ?, ?, ?)");
    r.Bind(1, request_id)
        .Bind(2, category)
        .Bind(3, std::int64_t{result.created})
        .Bind(4, JoinIds(result.view_ids))
        .Bind(5, static_cast<std::int64_t>(result.category_views))
        .Bind(6, now)
        .Bind(7, static_cast<std::int64_t>(result.version));
    if (r.Step() != SQLITE_DONE) return sqlite::ErrorStatus(db_, "cannot record request id");
  }
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return result;
}

StatusOr<std::uint64_t> SqliteStore::ReadSnapshot(
    const std::function<void(LoadedView&&)>& fn) const {
  std::lock_guard lock(mu_);
  // One read transaction: the version and the views of the same instant.
  sqlite::ReadTransaction read(db_);
  ORTHONET_RETURN_IF_ERROR(read.Begin());
  Stmt v(db_, "SELECT coalesce(max(seq), 0) FROM changes");
  if (v.Step() != SQLITE_ROW) return v.Error("cannot read the memory version");
  const auto version = static_cast<std::uint64_t>(v.Int(0));
  Stmt q(db_,
         "SELECT v.id, c.name, v.encoder, v.descriptor FROM views v "
         "JOIN categories c ON c.id = v.category_id ORDER BY v.id");
  if (!q.prepared()) return q.Error("cannot read views");
  int rc;
  while ((rc = q.Step()) == SQLITE_ROW) {
    fn(LoadedView{static_cast<std::uint64_t>(q.Int(0)), q.Text(1), q.Text(2), q.Floats(3)});
  }
  if (rc != SQLITE_DONE) return q.Error("cannot read views");
  return version;
}

StatusOr<std::vector<LoadedView>> SqliteStore::LoadViews(std::span<const std::uint64_t> ids) const {
  std::lock_guard lock(mu_);
  std::vector<LoadedView> out;
  Stmt q(db_,
         "SELECT v.id, c.name, v.encoder, v.descriptor FROM views v "
         "JOIN categories c ON c.id = v.category_id WHERE v.id = ?");
  for (std::uint64_t id : ids) {
    q.Reset();
    const int rc = q.Bind(1, static_cast<std::int64_t>(id)).Step();
    if (rc == SQLITE_ROW) {
      out.push_back({static_cast<std::uint64_t>(q.Int(0)), q.Text(1), q.Text(2), q.Floats(3)});
    } else if (rc != SQLITE_DONE) {
      return q.Error("cannot read views");
    }
  }
  std::sort(out.begin(), out.end(), [](auto& a, auto& b) { return a.id < b.id; });
  return out;
}

StatusOr<StoredViewCloud> SqliteStore::LoadViewCloud(std::uint64_t view_id) const {
  std::lock_guard lock(mu_);
  Stmt q(db_,
         "SELECT c.name, v.cloud_xyz, v.cloud_rgb, v.frame_id FROM views v "
         "JOIN categories c ON c.id = v.category_id WHERE v.id = ?");
  const int rc = q.Bind(1, static_cast<std::int64_t>(view_id)).Step();
  if (rc == SQLITE_DONE) return NoSuchView(view_id);
  if (rc != SQLITE_ROW) return q.Error("cannot read view " + std::to_string(view_id));
  return StoredViewCloud{q.Text(0), RawView{view_id, q.Floats(1), q.Bytes(2), q.Text(3)}};
}

StatusOr<std::uint64_t> SqliteStore::MemoryVersion() const {
  std::lock_guard lock(mu_);
  Stmt v(db_, "SELECT coalesce(max(seq), 0) FROM changes");
  if (v.Step() != SQLITE_ROW) return v.Error("cannot read the memory version");
  return static_cast<std::uint64_t>(v.Int(0));
}

StatusOr<std::vector<MemoryChange>> SqliteStore::ChangesAfter(std::uint64_t version,
                                                              std::size_t limit) const {
  std::lock_guard lock(mu_);
  Stmt q(db_,
         "SELECT seq, kind, category, target, view_ids FROM changes WHERE seq > ? "
         "ORDER BY seq LIMIT ?");
  q.Bind(1, static_cast<std::int64_t>(version)).Bind(2, static_cast<std::int64_t>(limit));
  std::vector<MemoryChange> out;
  int rc;
  while ((rc = q.Step()) == SQLITE_ROW) {
    std::optional<ChangeKind> kind = storage::ParseChangeKind(q.Text(1));
    if (!kind) {
      return UnknownChangeKind(q.Int(0), path_, q.Text(1));
    }
    out.push_back(
        {static_cast<std::uint64_t>(q.Int(0)), *kind, q.Text(2), q.Text(3), SplitIds(q.Text(4))});
  }
  if (rc != SQLITE_DONE) return q.Error("cannot read the change log");
  return out;
}

StatusOr<bool> SqliteStore::WaitForChange(std::uint64_t version,
                                          std::chrono::milliseconds timeout) const {
  // SQLite has no notifications: look at the version (an index lookup) every poll interval.
  const auto end = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    ORTHONET_ASSIGN_OR_RETURN(const std::uint64_t now, MemoryVersion());
    if (now != version) return true;
    const auto left = end - std::chrono::steady_clock::now();
    if (left <= std::chrono::steady_clock::duration::zero()) return false;
    std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(left, poll_));
  }
}

StatusOr<std::uint64_t> SqliteStore::Reencode(
    std::string_view encoder,
    const std::function<StatusOr<std::vector<float>>(const RawView&)>& encode,
    const std::function<void(std::uint64_t, std::uint64_t)>& progress) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  Transaction tx(db_);
  ORTHONET_RETURN_IF_ERROR(tx.Begin());
  std::uint64_t total = 0;
  {
    Stmt n(db_, "SELECT count(*) FROM views");
    n.Step();
    total = static_cast<std::uint64_t>(n.Int(0));
  }
  Stmt q(db_, "SELECT id, cloud_xyz, cloud_rgb, frame_id FROM views ORDER BY id");
  Stmt u(db_, "UPDATE views SET descriptor = ?, encoder = ? WHERE id = ?");
  std::uint64_t done = 0;
  int rc;
  while ((rc = q.Step()) == SQLITE_ROW) {
    RawView raw{static_cast<std::uint64_t>(q.Int(0)), q.Floats(1), q.Bytes(2), q.Text(3)};
    StatusOr<std::vector<float>> d = encode(raw);
    if (!d.ok()) {
      return Status(d.status().code(),
                    "view " + std::to_string(raw.id) + ": " + d.status().message());
    }
    u.Reset();
    u.BindBlob(1, d->data(), d->size() * sizeof(float))
        .Bind(2, encoder)
        .Bind(3, static_cast<std::int64_t>(raw.id));
    if (u.Step() != SQLITE_DONE) return sqlite::ErrorStatus(db_, "cannot update view");
    ++done;
    if (progress) progress(done, total);
  }
  if (rc != SQLITE_DONE) return q.Error("cannot read views");
  ORTHONET_RETURN_IF_ERROR(sqlite::AppendChange(db_, ChangeKind::kReencode, "", "", {}).status());
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return done;
}

StatusOr<std::vector<CategoryRecord>> SqliteStore::ListCategories() const {
  std::lock_guard lock(mu_);
  Stmt q(db_,
         "SELECT c.name, count(v.id), "
         "coalesce(sum(v.source = 'teach'), 0), coalesce(sum(v.source = 'correct'), 0), "
         "c.created_at, c.updated_at FROM categories c "
         "LEFT JOIN views v ON v.category_id = c.id GROUP BY c.id ORDER BY c.name");
  std::vector<CategoryRecord> out;
  int rc;
  while ((rc = q.Step()) == SQLITE_ROW) {
    out.push_back({q.Text(0), static_cast<std::uint64_t>(q.Int(1)),
                   static_cast<std::uint64_t>(q.Int(2)), static_cast<std::uint64_t>(q.Int(3)),
                   q.Int(4), q.Int(5)});
  }
  if (rc != SQLITE_DONE) return q.Error("cannot list categories");
  return out;
}

StatusOr<std::pair<CategoryRecord, std::vector<ViewRecord>>> SqliteStore::GetCategory(
    std::string_view category) const {
  std::lock_guard lock(mu_);
  std::pair<CategoryRecord, std::vector<ViewRecord>> out;
  Stmt c(db_, "SELECT c.id, c.name, c.created_at, c.updated_at FROM categories c WHERE c.name = ?");
  if (c.Bind(1, category).Step() != SQLITE_ROW) {
    return NoSuchCategory(category);
  }
  out.first.name = c.Text(1);
  out.first.created_at = c.Int(2);
  out.first.updated_at = c.Int(3);
  Stmt q(db_,
         "SELECT id, source, encoder, n_points, frame_id, client, coalesce(request_id, ''), "
         "created_at FROM views WHERE category_id = ? ORDER BY id");
  q.Bind(1, c.Int(0));
  int rc;
  while ((rc = q.Step()) == SQLITE_ROW) {
    ViewRecord v;
    v.id = static_cast<std::uint64_t>(q.Int(0));
    v.source = q.Text(1) == "correct" ? ViewSource::kCorrect : ViewSource::kTeach;
    v.encoder = q.Text(2);
    v.points = static_cast<std::uint64_t>(q.Int(3));
    v.frame_id = q.Text(4);
    v.client = q.Text(5);
    v.request_id = q.Text(6);
    v.created_at = q.Int(7);
    ++out.first.views;
    ++(v.source == ViewSource::kTeach ? out.first.taught_views : out.first.corrected_views);
    out.second.push_back(std::move(v));
  }
  if (rc != SQLITE_DONE) return q.Error("cannot read views");
  return out;
}

StatusOr<ForgottenCategory> SqliteStore::DeleteCategory(std::string_view category) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  Transaction tx(db_);
  ORTHONET_RETURN_IF_ERROR(tx.Begin());
  Stmt f(db_, "SELECT id FROM categories WHERE name = ?");
  if (f.Bind(1, category).Step() != SQLITE_ROW) {
    return NoSuchCategory(category, "nothing was removed");
  }
  const std::int64_t id = f.Int(0);
  Stmt d(db_, "DELETE FROM views WHERE category_id = ?");
  if (d.Bind(1, id).Step() != SQLITE_DONE) return sqlite::ErrorStatus(db_, "cannot remove views");
  const auto removed = static_cast<std::uint64_t>(sqlite3_changes(db_));
  Stmt c(db_, "DELETE FROM categories WHERE id = ?");
  if (c.Bind(1, id).Step() != SQLITE_DONE)
    return sqlite::ErrorStatus(db_, "cannot remove category");
  Stmt r(db_, "DELETE FROM requests WHERE category = ?");
  if (r.Bind(1, category).Step() != SQLITE_DONE)
    return sqlite::ErrorStatus(db_, "cannot remove requests");
  Stmt h(db_, "UPDATE classifier_outputs SET category = '' WHERE category = ?");
  if (h.Bind(1, category).Step() != SQLITE_DONE)
    return sqlite::ErrorStatus(db_, "cannot update the classifier's outputs");
  ForgottenCategory result{removed, 0};
  ORTHONET_ASSIGN_OR_RETURN(
      result.version, sqlite::AppendChange(db_, ChangeKind::kForgetCategory, category, "", {}));
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return result;
}

StatusOr<DeletedView> SqliteStore::DeleteView(std::uint64_t view_id) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  Transaction tx(db_);
  ORTHONET_RETURN_IF_ERROR(tx.Begin());
  Stmt f(db_,
         "SELECT c.id, c.name FROM views v JOIN categories c ON c.id = v.category_id "
         "WHERE v.id = ?");
  if (f.Bind(1, static_cast<std::int64_t>(view_id)).Step() != SQLITE_ROW) {
    return NoSuchView(view_id);
  }
  const std::int64_t category_id = f.Int(0);
  DeletedView result{f.Text(1), 0};
  Stmt d(db_, "DELETE FROM views WHERE id = ?");
  if (d.Bind(1, static_cast<std::int64_t>(view_id)).Step() != SQLITE_DONE) {
    return sqlite::ErrorStatus(db_, "cannot remove view");
  }
  Stmt n(db_, "SELECT count(*) FROM views WHERE category_id = ?");
  n.Bind(1, category_id).Step();
  result.category_views = static_cast<std::uint64_t>(n.Int(0));
  const std::int64_t now = static_cast<std::int64_t>(std::time(nullptr));
  Stmt u(db_, result.category_views == 0 ? "DELETE FROM categories WHERE id = ?2"
                                         : "UPDATE categories SET updated_at = ?1 WHERE id = ?2");
  if (u.Bind(1, now).Bind(2, category_id).Step() != SQLITE_DONE) {
    return sqlite::ErrorStatus(db_, "cannot update category");
  }
  ORTHONET_ASSIGN_OR_RETURN(result.version, sqlite::AppendChange(db_, ChangeKind::kDeleteView,
                                                                 result.category, "", {view_id}));
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return result;
}

StatusOr<RenameResult> SqliteStore::RenameCategory(std::string_view from, std::string_view to) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  ORTHONET_RETURN_IF_ERROR(CheckRename(from, to));
  std::lock_guard lock(mu_);
  Transaction tx(db_);
  ORTHONET_RETURN_IF_ERROR(tx.Begin());
  Stmt f(db_, "SELECT id FROM categories WHERE name = ?");
  if (f.Bind(1, from).Step() != SQLITE_ROW) {
    return NoSuchCategory(from, "nothing was renamed");
  }
  const std::int64_t from_id = f.Int(0);
  const std::int64_t now = static_cast<std::int64_t>(std::time(nullptr));
  RenameResult result;
  Stmt t(db_, "SELECT id FROM categories WHERE name = ?");
  std::int64_t to_id = from_id;
  if (t.Bind(1, to).Step() == SQLITE_ROW) {
    to_id = t.Int(0);
    result.merged = true;
    Stmt m(db_, "UPDATE views SET category_id = ? WHERE category_id = ?");
    if (m.Bind(1, to_id).Bind(2, from_id).Step() != SQLITE_DONE) {
      return sqlite::ErrorStatus(db_, "cannot move views");
    }
    result.moved_views = static_cast<std::uint64_t>(sqlite3_changes(db_));
    Stmt d(db_, "DELETE FROM categories WHERE id = ?");
    if (d.Bind(1, from_id).Step() != SQLITE_DONE)
      return sqlite::ErrorStatus(db_, "cannot merge category");
  } else {
    Stmt r(db_, "UPDATE categories SET name = ? WHERE id = ?");
    if (r.Bind(1, to).Bind(2, from_id).Step() != SQLITE_DONE) {
      return sqlite::ErrorStatus(db_, "cannot rename category");
    }
  }
  Stmt u(db_, "UPDATE categories SET updated_at = ? WHERE id = ?");
  if (u.Bind(1, now).Bind(2, to_id).Step() != SQLITE_DONE) {
    return sqlite::ErrorStatus(db_, "cannot update category");
  }
  Stmt q(db_, "UPDATE requests SET category = ? WHERE category = ?");
  if (q.Bind(1, to).Bind(2, from).Step() != SQLITE_DONE) {
    return sqlite::ErrorStatus(db_, "cannot update requests");
  }
  Stmt h(db_, "UPDATE classifier_outputs SET category = ? WHERE category = ?");
  if (h.Bind(1, to).Bind(2, from).Step() != SQLITE_DONE) {
    return sqlite::ErrorStatus(db_, "cannot update the classifier's outputs");
  }
  Stmt n(db_, "SELECT count(*) FROM views WHERE category_id = ?");
  n.Bind(1, to_id).Step();
  result.category_views = static_cast<std::uint64_t>(n.Int(0));
  if (!result.merged) result.moved_views = result.category_views;
  ORTHONET_ASSIGN_OR_RETURN(result.version,
                            sqlite::AppendChange(db_, ChangeKind::kRenameCategory, from, to, {}));
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return result;
}

// The classifier head's row and its outputs, removed together (a save replaces both).
constexpr const char* kClearClassifier = "DELETE FROM classifier; DELETE FROM classifier_outputs;";

StatusOr<std::uint64_t> sqlite::AppendChange(sqlite3* db, ChangeKind kind,
                                             std::string_view category, std::string_view target,
                                             const std::vector<std::uint64_t>& ids) {
  Stmt c(db,
         "INSERT INTO changes(seq, kind, category, target, view_ids, created_at) "
         "VALUES ((SELECT coalesce(max(seq), 0) + 1 FROM changes), ?, ?, ?, ?, ?)");
  c.Bind(1, ChangeKindName(kind))
      .Bind(2, category)
      .Bind(3, target)
      .Bind(4, JoinIds(ids))
      .Bind(5, static_cast<std::int64_t>(std::time(nullptr)));
  if (c.Step() != SQLITE_DONE) return sqlite::ErrorStatus(db, "cannot record the change");
  return static_cast<std::uint64_t>(sqlite3_last_insert_rowid(db));
}

Status sqlite::InsertClassifier(sqlite3* db, const ClassifierRecord& record) {
  Stmt c(db,
         "INSERT INTO classifier(id, encoder, views, last_view_id, weights, report, trained_at) "
         "VALUES (1, ?, ?, ?, ?, ?, ?)");
  c.Bind(1, record.encoder)
      .Bind(2, static_cast<std::int64_t>(record.views))
      .Bind(3, static_cast<std::int64_t>(record.last_view_id))
      .BindBlob(4, record.weights.data(), record.weights.size())
      .Bind(5, record.report)
      .Bind(6, record.trained_at);
  if (c.Step() != SQLITE_DONE) return sqlite::ErrorStatus(db, "cannot store the classifier");
  Stmt o(db, "INSERT INTO classifier_outputs(output, category) VALUES (?, ?)");
  for (std::size_t i = 0; i < record.categories.size(); ++i) {
    o.Reset();
    if (o.Bind(1, static_cast<std::int64_t>(i)).Bind(2, record.categories[i]).Step() !=
        SQLITE_DONE) {
      return sqlite::ErrorStatus(db, "cannot store the classifier's outputs");
    }
  }
  return Status::Ok();
}

Status SqliteStore::SaveClassifier(const ClassifierRecord& record) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  Transaction tx(db_);
  ORTHONET_RETURN_IF_ERROR(tx.Begin());
  ORTHONET_RETURN_IF_ERROR(sqlite::Exec(db_, kClearClassifier, "cannot replace the classifier"));
  ORTHONET_RETURN_IF_ERROR(sqlite::InsertClassifier(db_, record));
  ORTHONET_RETURN_IF_ERROR(sqlite::AppendChange(db_, ChangeKind::kClassifier, "", "", {}).status());
  return tx.Commit();
}

StatusOr<std::optional<ClassifierRecord>> SqliteStore::LoadClassifier() const {
  std::lock_guard lock(mu_);
  return LoadClassifierLocked();
}

StatusOr<std::optional<ClassifierRecord>> SqliteStore::LoadClassifierLocked() const {
  Stmt c(db_,
         "SELECT encoder, views, last_view_id, weights, report, trained_at FROM classifier "
         "WHERE id = 1");
  const int rc = c.Step();
  if (rc == SQLITE_DONE) return std::optional<ClassifierRecord>();
  if (rc != SQLITE_ROW) return c.Error("cannot read the classifier");
  ClassifierRecord r;
  r.encoder = c.Text(0);
  r.views = static_cast<std::uint64_t>(c.Int(1));
  r.last_view_id = static_cast<std::uint64_t>(c.Int(2));
  const std::vector<std::uint8_t> weights = c.Bytes(3);
  r.weights.assign(weights.begin(), weights.end());
  r.report = c.Text(4);
  r.trained_at = c.Int(5);
  Stmt o(db_, "SELECT category FROM classifier_outputs ORDER BY output");
  int step = 0;
  while ((step = o.Step()) == SQLITE_ROW) r.categories.push_back(o.Text(0));
  if (step != SQLITE_DONE) return o.Error("cannot read the classifier's outputs");
  return std::optional<ClassifierRecord>(std::move(r));
}

Status SqliteStore::DeleteClassifier() {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  Transaction tx(db_);
  ORTHONET_RETURN_IF_ERROR(tx.Begin());
  ORTHONET_RETURN_IF_ERROR(sqlite::Exec(db_, kClearClassifier, "cannot remove the classifier"));
  ORTHONET_RETURN_IF_ERROR(sqlite::AppendChange(db_, ChangeKind::kClassifier, "", "", {}).status());
  return tx.Commit();
}

StatusOr<std::vector<std::pair<std::string, std::uint64_t>>> SqliteStore::EncoderCounts() const {
  std::lock_guard lock(mu_);
  Stmt q(db_, "SELECT encoder, count(*) FROM views GROUP BY encoder ORDER BY encoder");
  std::vector<std::pair<std::string, std::uint64_t>> out;
  int rc;
  while ((rc = q.Step()) == SQLITE_ROW) {
    out.emplace_back(q.Text(0), static_cast<std::uint64_t>(q.Int(1)));
  }
  if (rc != SQLITE_DONE) return q.Error("cannot count views");
  return out;
}

StatusOr<std::uint64_t> SqliteStore::CountViews() const {
  std::lock_guard lock(mu_);
  Stmt q(db_, "SELECT count(*) FROM views");
  if (q.Step() != SQLITE_ROW) return q.Error("cannot count views");
  return static_cast<std::uint64_t>(q.Int(0));
}

StatusOr<std::uint64_t> SqliteStore::Backup(const std::string& destination) const {
  if (::access(destination.c_str(), F_OK) == 0) {
    return AlreadyExists(destination +
                         " exists already; choose a new name (backups never overwrite)");
  }
  sqlite3* reader = nullptr;
  // The way this connection was opened (an immutable read-only memory cannot be read otherwise).
  const int flags = SQLITE_OPEN_READONLY | (read_only_ ? SQLITE_OPEN_URI : 0);
  if (sqlite3_open_v2(read_only_ ? open_name_.c_str() : path_.c_str(), &reader, flags, nullptr) !=
      SQLITE_OK) {
    std::string msg = reader ? sqlite3_errmsg(reader) : "out of memory";
    sqlite3_close(reader);
    return Internal("cannot open " + path_ + " for the backup: " + msg);
  }
  sqlite3_busy_timeout(reader, 5000);
  Status result = Status::Ok();
  {
    Stmt v(reader, "VACUUM INTO ?");
    if (!v.prepared()) {
      result = v.Error("cannot prepare the backup");
    } else if (v.Bind(1, destination).Step() != SQLITE_DONE) {
      const int code = sqlite3_errcode(reader);
      std::string msg = "backup to " + destination + " failed: " + sqlite3_errmsg(reader);
      result = code == SQLITE_FULL       ? ResourceExhausted(msg)
               : code == SQLITE_CANTOPEN ? FailedPrecondition(msg + " (is the folder writable?)")
                                         : Internal(msg);
    }
  }
  sqlite3_close_v2(reader);
  if (!result.ok()) {
    ::unlink(destination.c_str());
    return result;
  }
  return sqlite::FileSize(destination);
}

std::uint64_t SqliteStore::StorageBytes() const {
  return sqlite::FileSize(path_) + sqlite::FileSize(path_ + "-wal");
}

}  // namespace orthonet
