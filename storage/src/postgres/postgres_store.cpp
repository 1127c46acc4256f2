#include "postgres_store.h"

#include <poll.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "../change_log.h"
#include "../store_rules.h"
#include "orthonet/core/status_macros.h"

// The memory's operations on PostgreSQL: each write one transaction under the fleet's write lock,
// the same statements as the SQLite backend's in PostgreSQL's dialect.
namespace orthonet {
namespace {

using pg::Params;
using pg::Result;
using storage::JoinIds;
using storage::SplitIds;

constexpr const char* kChannel = "orthonet_changes";

std::int64_t Now() { return static_cast<std::int64_t>(std::time(nullptr)); }
std::uint64_t U(std::int64_t v) { return static_cast<std::uint64_t>(v); }

}  // namespace

StatusOr<std::uint64_t> PostgresStore::AppendChange(ChangeKind kind, std::string_view category,
                                                    std::string_view target,
                                                    const std::vector<std::uint64_t>& ids) {
  ORTHONET_ASSIGN_OR_RETURN(
      Result r, c_->Exec("INSERT INTO changes(seq, kind, category, target, view_ids, created_at) "
                         "VALUES ((SELECT coalesce(max(seq), 0) + 1 FROM changes), $1, $2, $3, "
                         "$4, $5) RETURNING seq",
                         Params()
                             .Text(ChangeKindName(kind))
                             .Text(category)
                             .Text(target)
                             .Text(JoinIds(ids))
                             .Int(Now())));
  const std::uint64_t seq = U(r.Int(0, 0));
  // Delivered to the listeners when the transaction commits, never before.
  ORTHONET_RETURN_IF_ERROR(
      c_->Exec("SELECT pg_notify($1, $2)", Params().Text(kChannel).Text(std::to_string(seq)))
          .status());
  return seq;
}

StatusOr<InsertResult> PostgresStore::InsertViews(std::string_view category, ViewSource source,
                                                  std::string_view encoder,
                                                  std::span<const NewView> views,
                                                  std::string_view client,
                                                  std::string_view request_id) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  pg::Transaction tx(*c_);
  ORTHONET_RETURN_IF_ERROR(BeginWrite(tx));
  if (!request_id.empty()) {
    ORTHONET_ASSIGN_OR_RETURN(
        Result r, c_->Exec("SELECT category, created, view_ids, category_views, version "
                           "FROM requests WHERE request_id = $1",
                           Params().Text(request_id)));
    if (r.rows() == 1) {
      return ReplayRequest({.category = r.Text(0, 0),
                            .created = r.Int(0, 1) != 0,
                            .view_ids = r.Text(0, 2),
                            .category_views = U(r.Int(0, 3)),
                            .version = U(r.Int(0, 4))},
                           request_id, category);
    }
  }
  const std::int64_t now = Now();
  InsertResult result;
  result.category = std::string(category);
  std::int64_t category_id = 0;
  {
    ORTHONET_ASSIGN_OR_RETURN(
        Result f, c_->Exec("SELECT id FROM categories WHERE name = $1", Params().Text(category)));
    if (f.rows() == 1) {
      category_id = f.Int(0, 0);
    } else {
      ORTHONET_ASSIGN_OR_RETURN(Result c,
                                c_->Exec("INSERT INTO categories(name, created_at, updated_at) "
                                         "VALUES ($1, $2, $2) RETURNING id",
                                         Params().Text(category).Int(now)));
      category_id = c.Int(0, 0);
      result.created = true;
    }
  }
  for (const NewView& v : views) {
    ORTHONET_ASSIGN_OR_RETURN(
        Result r,
        c_->Exec("INSERT INTO views(category_id, source, encoder, descriptor, cloud_xyz, "
                 "cloud_rgb, frame_id, n_points, client, request_id, created_at) "
                 "VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, NULLIF($10, ''), $11) RETURNING id",
                 Params()
                     .Int(category_id)
                     .Text(ViewSourceName(source))
                     .Text(encoder)
                     .Blob(v.descriptor.data(), v.descriptor.size() * sizeof(float))
                     .Blob(v.xyz.data(), v.xyz.size() * sizeof(float))
                     .Blob(v.rgb.data(), v.rgb.size())
                     .Text(v.frame_id)
                     .Int(static_cast<std::int64_t>(v.xyz.size() / 3))
                     .Text(client)
                     .Text(request_id)
                     .Int(now)));
    result.view_ids.push_back(U(r.Int(0, 0)));
  }
  ORTHONET_RETURN_IF_ERROR(c_->Exec("UPDATE categories SET updated_at = $1 WHERE id = $2",
                                    Params().Int(now).Int(category_id))
                               .status());
  {
    ORTHONET_ASSIGN_OR_RETURN(
        Result n,
        c_->Exec("SELECT count(*) FROM views WHERE category_id = $1", Params().Int(category_id)));
    result.category_views = U(n.Int(0, 0));
  }
  ORTHONET_ASSIGN_OR_RETURN(result.version,
                            AppendChange(ChangeKind::kViews, category, "", result.view_ids));
  if (!request_id.empty()) {
    ORTHONET_RETURN_IF_ERROR(
        c_->Exec("INSERT INTO requests(request_id, category, created, view_ids, category_views, "
                 "created_at, version) VALUES ($1, $2, $3, $4, $5, $6, $7)",
                 Params()
                     .Text(request_id)
                     .Text(category)
                     .Int(result.created)
                     .Text(JoinIds(result.view_ids))
                     .Int(static_cast<std::int64_t>(result.category_views))
                     .Int(now)
                     .Int(static_cast<std::int64_t>(result.version)))
            .status());
  }
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return result;
}

StatusOr<std::uint64_t> PostgresStore::ReadSnapshot(
    const std::function<void(LoadedView&&)>& fn) const {
  std::lock_guard lock(mu_);
  pg::Transaction tx(*c_);
  // One snapshot: the version and the views of the same instant.
  ORTHONET_RETURN_IF_ERROR(tx.Begin("BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY"));
  ORTHONET_ASSIGN_OR_RETURN(Result v, c_->Exec("SELECT coalesce(max(seq), 0) FROM changes"));
  const std::uint64_t version = U(v.Int(0, 0));
  // In pages by id, so that a large memory never sits in one result in RAM twice.
  std::int64_t after = 0;
  for (;;) {
    ORTHONET_ASSIGN_OR_RETURN(Result q,
                              c_->Exec("SELECT v.id, c.name, v.encoder, v.descriptor FROM views v "
                                       "JOIN categories c ON c.id = v.category_id WHERE v.id > $1 "
                                       "ORDER BY v.id LIMIT 2000",
                                       Params().Int(after)));
    for (int i = 0; i < q.rows(); ++i) {
      after = q.Int(i, 0);
      fn(LoadedView{U(after), q.Text(i, 1), q.Text(i, 2), q.Floats(i, 3)});
    }
    if (q.rows() < 2000) break;
  }
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return version;
}

StatusOr<std::vector<LoadedView>> PostgresStore::LoadViews(
    std::span<const std::uint64_t> ids) const {
  std::lock_guard lock(mu_);
  std::vector<LoadedView> out;
  if (ids.empty()) return out;
  ORTHONET_ASSIGN_OR_RETURN(
      Result q, c_->Exec("SELECT v.id, c.name, v.encoder, v.descriptor FROM views v "
                         "JOIN categories c ON c.id = v.category_id "
                         "WHERE v.id = ANY(string_to_array($1, ',')::bigint[]) ORDER BY v.id",
                         Params().Text(JoinIds({ids.begin(), ids.end()}))));
  for (int i = 0; i < q.rows(); ++i) {
    out.push_back({U(q.Int(i, 0)), q.Text(i, 1), q.Text(i, 2), q.Floats(i, 3)});
  }
  return out;
}

StatusOr<StoredViewCloud> PostgresStore::LoadViewCloud(std::uint64_t view_id) const {
  std::lock_guard lock(mu_);
  ORTHONET_ASSIGN_OR_RETURN(
      Result q, c_->Exec("SELECT c.name, v.cloud_xyz, coalesce(v.cloud_rgb, ''::bytea), v.frame_id "
                         "FROM views v JOIN categories c ON c.id = v.category_id WHERE v.id = $1",
                         Params().Int(static_cast<std::int64_t>(view_id))));
  if (q.rows() == 0) return NoSuchView(view_id);
  return StoredViewCloud{q.Text(0, 0),
                         RawView{view_id, q.Floats(0, 1), q.Bytes(0, 2), q.Text(0, 3)}};
}

StatusOr<std::uint64_t> PostgresStore::MemoryVersion() const {
  std::lock_guard lock(mu_);
  ORTHONET_ASSIGN_OR_RETURN(Result v, c_->Exec("SELECT coalesce(max(seq), 0) FROM changes"));
  return U(v.Int(0, 0));
}

StatusOr<std::vector<MemoryChange>> PostgresStore::ChangesAfter(std::uint64_t version,
                                                                std::size_t limit) const {
  std::lock_guard lock(mu_);
  ORTHONET_ASSIGN_OR_RETURN(
      Result q,
      c_->Exec(
          "SELECT seq, kind, category, target, view_ids FROM changes "
          "WHERE seq > $1 ORDER BY seq LIMIT $2",
          Params().Int(static_cast<std::int64_t>(version)).Int(static_cast<std::int64_t>(limit))));
  std::vector<MemoryChange> out;
  for (int i = 0; i < q.rows(); ++i) {
    std::optional<ChangeKind> kind = storage::ParseChangeKind(q.Text(i, 1));
    if (!kind) {
      return UnknownChangeKind(q.Int(i, 0), shown_, q.Text(i, 1));
    }
    out.push_back({U(q.Int(i, 0)), *kind, q.Text(i, 2), q.Text(i, 3), SplitIds(q.Text(i, 4))});
  }
  return out;
}

StatusOr<bool> PostgresStore::WaitForChange(std::uint64_t version,
                                            std::chrono::milliseconds timeout) const {
  std::lock_guard lock(listen_mu_);
  const auto end = std::chrono::steady_clock::now() + timeout;
  bool fresh = false;
  if (!listener_ || PQstatus(listener_->raw()) != CONNECTION_OK) {
    listener_.reset();
    ORTHONET_ASSIGN_OR_RETURN(listener_, pg::Connection::Open(uri_, shown_));
    ORTHONET_RETURN_IF_ERROR(
        listener_->ExecScript("LISTEN orthonet_changes", "cannot listen for changes"));
    fresh = true;
  }
  if (fresh) {
    // Changes committed before LISTEN took effect were never notified to this connection.
    ORTHONET_ASSIGN_OR_RETURN(Result v,
                              listener_->Exec("SELECT coalesce(max(seq), 0) FROM changes"));
    if (U(v.Int(0, 0)) != version) return true;
  }
  PGconn* conn = listener_->raw();
  for (;;) {
    if (PQconsumeInput(conn) == 0) {
      return Unavailable(pg::UnreachableMessage(shown_, PQerrorMessage(conn)));
    }
    bool notified = false;
    while (PGnotify* n = PQnotifies(conn)) {
      notified = true;
      PQfreemem(n);
    }
    if (notified) return true;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        end - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      // No notification: look at the version anyway (one index lookup per wait), so that a
      // notification lost with a connection, or a LISTEN a reset dropped, costs one wait and
      // never leaves the follower behind.
      ORTHONET_ASSIGN_OR_RETURN(const std::uint64_t now, MemoryVersion());
      return now != version;
    }
    pollfd p{PQsocket(conn), POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) < 0 && errno != EINTR) {
      return Unavailable(pg::UnreachableMessage(shown_, std::strerror(errno)));
    }
  }
}

StatusOr<std::uint64_t> PostgresStore::Reencode(
    std::string_view encoder,
    const std::function<StatusOr<std::vector<float>>(const RawView&)>& encode,
    const std::function<void(std::uint64_t, std::uint64_t)>& progress) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  pg::Transaction tx(*c_);
  ORTHONET_RETURN_IF_ERROR(BeginWrite(tx));
  ORTHONET_ASSIGN_OR_RETURN(Result n, c_->Exec("SELECT count(*) FROM views"));
  const std::uint64_t total = U(n.Int(0, 0));
  std::uint64_t done = 0;
  std::int64_t after = 0;
  for (;;) {
    ORTHONET_ASSIGN_OR_RETURN(
        Result q, c_->Exec("SELECT id, cloud_xyz, coalesce(cloud_rgb, ''::bytea), frame_id "
                           "FROM views WHERE id > $1 ORDER BY id LIMIT 500",
                           Params().Int(after)));
    for (int i = 0; i < q.rows(); ++i) {
      after = q.Int(i, 0);
      RawView raw{U(after), q.Floats(i, 1), q.Bytes(i, 2), q.Text(i, 3)};
      StatusOr<std::vector<float>> d = encode(raw);
      if (!d.ok()) {
        return Status(d.status().code(),
                      "view " + std::to_string(raw.id) + ": " + d.status().message());
      }
      ORTHONET_RETURN_IF_ERROR(
          c_->Exec("UPDATE views SET descriptor = $1, encoder = $2 WHERE id = $3",
                   Params().Blob(d->data(), d->size() * sizeof(float)).Text(encoder).Int(after))
              .status());
      ++done;
      if (progress) progress(done, total);
    }
    if (q.rows() < 500) break;
  }
  ORTHONET_RETURN_IF_ERROR(AppendChange(ChangeKind::kReencode, "", "", {}).status());
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return done;
}

StatusOr<std::vector<CategoryRecord>> PostgresStore::ListCategories() const {
  std::lock_guard lock(mu_);
  ORTHONET_ASSIGN_OR_RETURN(
      Result q,
      c_->Exec("SELECT c.name, count(v.id), "
               "coalesce(sum(CASE WHEN v.source = 'teach' THEN 1 ELSE 0 END), 0)::bigint, "
               "coalesce(sum(CASE WHEN v.source = 'correct' THEN 1 ELSE 0 END), 0)::bigint, "
               "c.created_at, c.updated_at FROM categories c "
               "LEFT JOIN views v ON v.category_id = c.id GROUP BY c.id ORDER BY c.name "
               "COLLATE \"C\""));
  std::vector<CategoryRecord> out;
  for (int i = 0; i < q.rows(); ++i) {
    out.push_back(
        {q.Text(i, 0), U(q.Int(i, 1)), U(q.Int(i, 2)), U(q.Int(i, 3)), q.Int(i, 4), q.Int(i, 5)});
  }
  return out;
}

StatusOr<std::pair<CategoryRecord, std::vector<ViewRecord>>> PostgresStore::GetCategory(
    std::string_view category) const {
  std::lock_guard lock(mu_);
  std::pair<CategoryRecord, std::vector<ViewRecord>> out;
  ORTHONET_ASSIGN_OR_RETURN(
      Result c, c_->Exec("SELECT id, name, created_at, updated_at FROM categories WHERE name = $1",
                         Params().Text(category)));
  if (c.rows() != 1) {
    return NoSuchCategory(category);
  }
  out.first.name = c.Text(0, 1);
  out.first.created_at = c.Int(0, 2);
  out.first.updated_at = c.Int(0, 3);
  ORTHONET_ASSIGN_OR_RETURN(
      Result q, c_->Exec("SELECT id, source, encoder, n_points, frame_id, client, "
                         "coalesce(request_id, ''), created_at FROM views WHERE category_id = $1 "
                         "ORDER BY id",
                         Params().Int(c.Int(0, 0))));
  for (int i = 0; i < q.rows(); ++i) {
    ViewRecord v;
    v.id = U(q.Int(i, 0));
    v.source = q.Text(i, 1) == "correct" ? ViewSource::kCorrect : ViewSource::kTeach;
    v.encoder = q.Text(i, 2);
    v.points = U(q.Int(i, 3));
    v.frame_id = q.Text(i, 4);
    v.client = q.Text(i, 5);
    v.request_id = q.Text(i, 6);
    v.created_at = q.Int(i, 7);
    ++out.first.views;
    ++(v.source == ViewSource::kTeach ? out.first.taught_views : out.first.corrected_views);
    out.second.push_back(std::move(v));
  }
  return out;
}

StatusOr<ForgottenCategory> PostgresStore::DeleteCategory(std::string_view category) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  pg::Transaction tx(*c_);
  ORTHONET_RETURN_IF_ERROR(BeginWrite(tx));
  ORTHONET_ASSIGN_OR_RETURN(
      Result f, c_->Exec("SELECT id FROM categories WHERE name = $1", Params().Text(category)));
  if (f.rows() != 1) {
    return NoSuchCategory(category, "nothing was removed");
  }
  const std::int64_t id = f.Int(0, 0);
  ORTHONET_ASSIGN_OR_RETURN(
      Result d, c_->Exec("WITH gone AS (DELETE FROM views WHERE category_id = $1 RETURNING 1) "
                         "SELECT count(*) FROM gone",
                         Params().Int(id)));
  ForgottenCategory result{U(d.Int(0, 0)), 0};
  ORTHONET_RETURN_IF_ERROR(
      c_->Exec("DELETE FROM categories WHERE id = $1", Params().Int(id)).status());
  ORTHONET_RETURN_IF_ERROR(
      c_->Exec("DELETE FROM requests WHERE category = $1", Params().Text(category)).status());
  ORTHONET_RETURN_IF_ERROR(
      c_->Exec("UPDATE classifier_outputs SET category = '' WHERE category = $1",
               Params().Text(category))
          .status());
  ORTHONET_ASSIGN_OR_RETURN(result.version,
                            AppendChange(ChangeKind::kForgetCategory, category, "", {}));
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return result;
}

StatusOr<DeletedView> PostgresStore::DeleteView(std::uint64_t view_id) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  pg::Transaction tx(*c_);
  ORTHONET_RETURN_IF_ERROR(BeginWrite(tx));
  const auto id = static_cast<std::int64_t>(view_id);
  ORTHONET_ASSIGN_OR_RETURN(Result f, c_->Exec("SELECT c.id, c.name FROM views v JOIN categories c "
                                               "ON c.id = v.category_id WHERE v.id = $1",
                                               Params().Int(id)));
  if (f.rows() != 1) {
    return NoSuchView(view_id);
  }
  const std::int64_t category_id = f.Int(0, 0);
  DeletedView result{f.Text(0, 1), 0, 0};
  ORTHONET_RETURN_IF_ERROR(c_->Exec("DELETE FROM views WHERE id = $1", Params().Int(id)).status());
  ORTHONET_ASSIGN_OR_RETURN(Result n, c_->Exec("SELECT count(*) FROM views WHERE category_id = $1",
                                               Params().Int(category_id)));
  result.category_views = U(n.Int(0, 0));
  if (result.category_views == 0) {
    ORTHONET_RETURN_IF_ERROR(
        c_->Exec("DELETE FROM categories WHERE id = $1", Params().Int(category_id)).status());
  } else {
    ORTHONET_RETURN_IF_ERROR(c_->Exec("UPDATE categories SET updated_at = $1 WHERE id = $2",
                                      Params().Int(Now()).Int(category_id))
                                 .status());
  }
  ORTHONET_ASSIGN_OR_RETURN(result.version,
                            AppendChange(ChangeKind::kDeleteView, result.category, "", {view_id}));
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return result;
}

StatusOr<RenameResult> PostgresStore::RenameCategory(std::string_view from, std::string_view to) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  ORTHONET_RETURN_IF_ERROR(CheckRename(from, to));
  std::lock_guard lock(mu_);
  pg::Transaction tx(*c_);
  ORTHONET_RETURN_IF_ERROR(BeginWrite(tx));
  ORTHONET_ASSIGN_OR_RETURN(
      Result f, c_->Exec("SELECT id FROM categories WHERE name = $1", Params().Text(from)));
  if (f.rows() != 1) {
    return NoSuchCategory(from, "nothing was renamed");
  }
  const std::int64_t from_id = f.Int(0, 0);
  RenameResult result;
  ORTHONET_ASSIGN_OR_RETURN(
      Result t, c_->Exec("SELECT id FROM categories WHERE name = $1", Params().Text(to)));
  std::int64_t to_id = from_id;
  if (t.rows() == 1) {
    to_id = t.Int(0, 0);
    result.merged = true;
    ORTHONET_ASSIGN_OR_RETURN(
        Result m, c_->Exec("WITH moved AS (UPDATE views SET category_id = $1 "
                           "WHERE category_id = $2 RETURNING 1) SELECT count(*) FROM moved",
                           Params().Int(to_id).Int(from_id)));
    result.moved_views = U(m.Int(0, 0));
    ORTHONET_RETURN_IF_ERROR(
        c_->Exec("DELETE FROM categories WHERE id = $1", Params().Int(from_id)).status());
  } else {
    ORTHONET_RETURN_IF_ERROR(
        c_->Exec("UPDATE categories SET name = $1 WHERE id = $2", Params().Text(to).Int(from_id))
            .status());
  }
  ORTHONET_RETURN_IF_ERROR(c_->Exec("UPDATE categories SET updated_at = $1 WHERE id = $2",
                                    Params().Int(Now()).Int(to_id))
                               .status());
  ORTHONET_RETURN_IF_ERROR(c_->Exec("UPDATE requests SET category = $1 WHERE category = $2",
                                    Params().Text(to).Text(from))
                               .status());
  ORTHONET_RETURN_IF_ERROR(
      c_->Exec("UPDATE classifier_outputs SET category = $1 WHERE category = $2",
               Params().Text(to).Text(from))
          .status());
  ORTHONET_ASSIGN_OR_RETURN(
      Result n, c_->Exec("SELECT count(*) FROM views WHERE category_id = $1", Params().Int(to_id)));
  result.category_views = U(n.Int(0, 0));
  if (!result.merged) result.moved_views = result.category_views;
  ORTHONET_ASSIGN_OR_RETURN(result.version,
                            AppendChange(ChangeKind::kRenameCategory, from, to, {}));
  ORTHONET_RETURN_IF_ERROR(tx.Commit());
  return result;
}

Status pg::InsertClassifier(Connection& c, const ClassifierRecord& record) {
  ORTHONET_RETURN_IF_ERROR(
      c.Exec("INSERT INTO classifier(id, encoder, views, last_view_id, weights, report, "
             "trained_at) VALUES (1, $1, $2, $3, $4, $5, $6)",
             Params()
                 .Text(record.encoder)
                 .Int(static_cast<std::int64_t>(record.views))
                 .Int(static_cast<std::int64_t>(record.last_view_id))
                 .Blob(record.weights.data(), record.weights.size())
                 .Text(record.report)
                 .Int(record.trained_at))
          .status());
  for (std::size_t i = 0; i < record.categories.size(); ++i) {
    ORTHONET_RETURN_IF_ERROR(
        c.Exec("INSERT INTO classifier_outputs(output, category) VALUES ($1, $2)",
               Params().Int(static_cast<std::int64_t>(i)).Text(record.categories[i]))
            .status());
  }
  return Status::Ok();
}

Status PostgresStore::SaveClassifier(const ClassifierRecord& record) {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  pg::Transaction tx(*c_);
  ORTHONET_RETURN_IF_ERROR(BeginWrite(tx));
  ORTHONET_RETURN_IF_ERROR(c_->ExecScript("DELETE FROM classifier; DELETE FROM classifier_outputs",
                                          "cannot replace the classifier"));
  ORTHONET_RETURN_IF_ERROR(pg::InsertClassifier(*c_, record));
  ORTHONET_RETURN_IF_ERROR(AppendChange(ChangeKind::kClassifier, "", "", {}).status());
  return tx.Commit();
}

StatusOr<std::optional<ClassifierRecord>> PostgresStore::LoadClassifier() const {
  std::lock_guard lock(mu_);
  return LoadClassifierLocked();
}

StatusOr<std::optional<ClassifierRecord>> PostgresStore::LoadClassifierLocked() const {
  ORTHONET_ASSIGN_OR_RETURN(
      Result c, c_->Exec("SELECT encoder, views, last_view_id, weights, report, trained_at "
                         "FROM classifier WHERE id = 1"));
  if (c.rows() == 0) return std::optional<ClassifierRecord>();
  ClassifierRecord r;
  r.encoder = c.Text(0, 0);
  r.views = U(c.Int(0, 1));
  r.last_view_id = U(c.Int(0, 2));
  r.weights = c.Text(0, 3);
  r.report = c.Text(0, 4);
  r.trained_at = c.Int(0, 5);
  ORTHONET_ASSIGN_OR_RETURN(Result o,
                            c_->Exec("SELECT category FROM classifier_outputs ORDER BY output"));
  for (int i = 0; i < o.rows(); ++i) r.categories.push_back(o.Text(i, 0));
  return std::optional<ClassifierRecord>(std::move(r));
}

Status PostgresStore::DeleteClassifier() {
  ORTHONET_RETURN_IF_ERROR(CheckWritable());
  std::lock_guard lock(mu_);
  pg::Transaction tx(*c_);
  ORTHONET_RETURN_IF_ERROR(BeginWrite(tx));
  ORTHONET_RETURN_IF_ERROR(c_->ExecScript("DELETE FROM classifier; DELETE FROM classifier_outputs",
                                          "cannot remove the classifier"));
  ORTHONET_RETURN_IF_ERROR(AppendChange(ChangeKind::kClassifier, "", "", {}).status());
  return tx.Commit();
}

StatusOr<std::vector<std::pair<std::string, std::uint64_t>>> PostgresStore::EncoderCounts() const {
  std::lock_guard lock(mu_);
  ORTHONET_ASSIGN_OR_RETURN(
      Result q, c_->Exec("SELECT encoder, count(*) FROM views GROUP BY encoder ORDER BY encoder"));
  std::vector<std::pair<std::string, std::uint64_t>> out;
  for (int i = 0; i < q.rows(); ++i) out.emplace_back(q.Text(i, 0), U(q.Int(i, 1)));
  return out;
}

StatusOr<std::uint64_t> PostgresStore::CountViews() const {
  std::lock_guard lock(mu_);
  ORTHONET_ASSIGN_OR_RETURN(Result q, c_->Exec("SELECT count(*) FROM views"));
  return U(q.Int(0, 0));
}

std::uint64_t PostgresStore::StorageBytes() const {
  std::lock_guard lock(mu_);
  StatusOr<Result> q = c_->Exec("SELECT pg_database_size(current_database())");
  return q.ok() ? U(q->Int(0, 0)) : 0;
}

}  // namespace orthonet
