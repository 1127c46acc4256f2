#include <algorithm>
#include <set>

#include "../change_log.h"
#include "../store_rules.h"
#include "orthonet/core/status_macros.h"
#include "sql_memory_store.h"

// The memory's reads, under the connection's mutex; ReadSnapshot's in one snapshot transaction.
namespace orthonet {
namespace {

using sql::Params;
using sql::Rows;

// A stored view's row as the loaders read it: id, category, encoder, descriptor, object.
constexpr const char* kLoadedViews =
    "SELECT v.id, c.name, v.encoder, v.descriptor, v.object_name FROM views v "
    "JOIN categories c ON c.id = v.category_id ";

LoadedView Loaded(const sql::Row& row) {
  return LoadedView{row.Count(0), row.Text(1), row.Text(2), row.Floats(3), row.Text(4)};
}

}  // namespace

StatusOr<std::uint64_t> SqlMemoryStore::VersionLocked() const {
  ORTHONET_ASSIGN_OR_RETURN(Rows v, dialect_->Run("SELECT coalesce(max(seq), 0) FROM changes", {},
                                                  "cannot read the memory version"));
  return v.Count(0, 0);
}

StatusOr<std::uint64_t> SqlMemoryStore::ReadSnapshot(
    const std::function<void(LoadedView&&)>& fn) const {
  std::lock_guard lock(mu_);
  // The version and the views of the same instant.
  sql::Transaction read(*dialect_);
  ORTHONET_RETURN_IF_ERROR(read.Begin(sql::TransactionKind::kSnapshot));
  ORTHONET_ASSIGN_OR_RETURN(const std::uint64_t version, VersionLocked());
  // Pages in id order: a large memory's rows are never all in RAM twice.
  constexpr std::int64_t kPage = 2000;
  std::int64_t after = 0;
  for (;;) {
    ORTHONET_ASSIGN_OR_RETURN(
        const std::size_t n,
        dialect_->Each(std::string(kLoadedViews) + "WHERE v.id > ? ORDER BY v.id LIMIT ?",
                       Params().Int(after).Int(kPage), "cannot read views",
                       [&](const sql::Row& row) {
                         after = row.Int(0);
                         fn(Loaded(row));
                         return Status::Ok();
                       }));
    if (n < static_cast<std::size_t>(kPage)) break;
  }
  ORTHONET_RETURN_IF_ERROR(read.Commit());
  return version;
}

StatusOr<std::vector<LoadedView>> SqlMemoryStore::LoadViews(
    std::span<const std::uint64_t> ids) const {
  std::lock_guard lock(mu_);
  std::vector<LoadedView> out;
  // A few hundred ids per statement, well inside both databases' limits on parameters.
  constexpr std::size_t kChunk = 256;
  for (std::size_t start = 0; start < ids.size(); start += kChunk) {
    const std::span<const std::uint64_t> chunk =
        ids.subspan(start, std::min(kChunk, ids.size() - start));
    std::string sql = std::string(kLoadedViews) + "WHERE v.id IN (";
    Params params;
    for (std::size_t i = 0; i < chunk.size(); ++i) {
      sql += i == 0 ? "?" : ", ?";
      params.Unsigned(chunk[i]);
    }
    ORTHONET_RETURN_IF_ERROR(dialect_
                                 ->Each(sql + ")", params, "cannot read views",
                                        [&](const sql::Row& row) {
                                          out.push_back(Loaded(row));
                                          return Status::Ok();
                                        })
                                 .status());
  }
  std::sort(out.begin(), out.end(), [](auto& a, auto& b) { return a.id < b.id; });
  return out;
}

StatusOr<StoredViewCloud> SqlMemoryStore::LoadViewCloud(std::uint64_t view_id) const {
  std::lock_guard lock(mu_);
  ORTHONET_ASSIGN_OR_RETURN(
      Rows q,
      dialect_->Run("SELECT c.name, v.cloud_xyz, v.cloud_rgb, v.frame_id FROM views v "
                    "JOIN categories c ON c.id = v.category_id WHERE v.id = ?",
                    Params().Unsigned(view_id), "cannot read view " + std::to_string(view_id)));
  if (q.empty()) return NoSuchView(view_id);
  return StoredViewCloud{q.Text(0, 0),
                         RawView{view_id, q.Floats(0, 1), q.Bytes(0, 2), q.Text(0, 3)}};
}

StatusOr<std::uint64_t> SqlMemoryStore::MemoryVersion() const {
  std::lock_guard lock(mu_);
  return VersionLocked();
}

StatusOr<std::vector<MemoryChange>> SqlMemoryStore::ChangesAfter(std::uint64_t version,
                                                                 std::size_t limit) const {
  std::lock_guard lock(mu_);
  ORTHONET_ASSIGN_OR_RETURN(
      Rows q,
      dialect_->Run("SELECT seq, kind, category, target, view_ids FROM changes "
                    "WHERE seq > ? ORDER BY seq LIMIT ?",
                    Params().Unsigned(version).Unsigned(limit), "cannot read the change log"));
  std::vector<MemoryChange> out;
  for (int i = 0; i < q.size(); ++i) {
    std::optional<ChangeKind> kind = storage::ParseChangeKind(q.Text(i, 1));
    if (!kind) return UnknownChangeKind(q.Int(i, 0), shown_, q.Text(i, 1));
    out.push_back(
        {q.Count(i, 0), *kind, q.Text(i, 2), q.Text(i, 3), storage::SplitIds(q.Text(i, 4))});
  }
  return out;
}

StatusOr<std::vector<CategoryRecord>> SqlMemoryStore::ListCategories() const {
  std::lock_guard lock(mu_);
  ORTHONET_ASSIGN_OR_RETURN(
      Rows q, dialect_->Run("SELECT c.name, count(v.id), "
                            "coalesce(sum(CASE WHEN v.source = 'teach' THEN 1 ELSE 0 END), 0), "
                            "coalesce(sum(CASE WHEN v.source = 'correct' THEN 1 ELSE 0 END), 0), "
                            "c.created_at, c.updated_at, "
                            "coalesce(sum(CASE WHEN v.object_name = '' THEN 1 ELSE 0 END), 0) + "
                            "count(DISTINCT NULLIF(v.object_name, '')) FROM categories c "
                            "LEFT JOIN views v ON v.category_id = c.id GROUP BY c.id, c.name",
                            {}, "cannot list categories"));
  std::vector<CategoryRecord> out;
  for (int i = 0; i < q.size(); ++i) {
    out.push_back({q.Text(i, 0), q.Count(i, 1), q.Count(i, 2), q.Count(i, 3), q.Int(i, 4),
                   q.Int(i, 5), q.Count(i, 6)});
  }
  // Byte order, whatever the database's collation.
  std::sort(out.begin(), out.end(), [](auto& a, auto& b) { return a.name < b.name; });
  return out;
}

StatusOr<std::pair<CategoryRecord, std::vector<ViewRecord>>> SqlMemoryStore::GetCategory(
    std::string_view category) const {
  std::lock_guard lock(mu_);
  std::pair<CategoryRecord, std::vector<ViewRecord>> out;
  ORTHONET_ASSIGN_OR_RETURN(
      Rows c,
      dialect_->Run("SELECT id, name, created_at, updated_at FROM categories WHERE name = ?",
                    Params().Text(category), "cannot look up the category"));
  if (c.empty()) return NoSuchCategory(category);
  out.first.name = c.Text(0, 1);
  out.first.created_at = c.Int(0, 2);
  out.first.updated_at = c.Int(0, 3);
  std::set<std::string> named;
  ORTHONET_ASSIGN_OR_RETURN(Rows q,
                            dialect_->Run("SELECT id, source, encoder, n_points, frame_id, client, "
                                          "coalesce(request_id, ''), created_at, object_name "
                                          "FROM views "
                                          "WHERE category_id = ? ORDER BY id",
                                          Params().Int(c.Int(0, 0)), "cannot read views"));
  for (int i = 0; i < q.size(); ++i) {
    ViewRecord v;
    v.id = q.Count(i, 0);
    v.source = q.Text(i, 1) == "correct" ? ViewSource::kCorrect : ViewSource::kTeach;
    v.encoder = q.Text(i, 2);
    v.points = q.Count(i, 3);
    v.frame_id = q.Text(i, 4);
    v.client = q.Text(i, 5);
    v.request_id = q.Text(i, 6);
    v.created_at = q.Int(i, 7);
    v.object = q.Text(i, 8);
    if (v.object.empty() || named.insert(v.object).second) ++out.first.objects;
    ++out.first.views;
    ++(v.source == ViewSource::kTeach ? out.first.taught_views : out.first.corrected_views);
    out.second.push_back(std::move(v));
  }
  return out;
}

StatusOr<std::optional<ClassifierRecord>> SqlMemoryStore::LoadClassifier() const {
  std::lock_guard lock(mu_);
  return LoadClassifierLocked();
}

StatusOr<std::optional<ClassifierRecord>> SqlMemoryStore::LoadClassifierLocked() const {
  ORTHONET_ASSIGN_OR_RETURN(
      Rows c, dialect_->Run("SELECT encoder, views, last_view_id, weights, report, trained_at "
                            "FROM classifier WHERE id = 1",
                            {}, "cannot read the classifier"));
  if (c.empty()) return std::optional<ClassifierRecord>();
  ClassifierRecord r;
  r.encoder = c.Text(0, 0);
  r.views = c.Count(0, 1);
  r.last_view_id = c.Count(0, 2);
  r.weights = c.Text(0, 3);
  r.report = c.Text(0, 4);
  r.trained_at = c.Int(0, 5);
  ORTHONET_ASSIGN_OR_RETURN(
      Rows o, dialect_->Run("SELECT category FROM classifier_outputs ORDER BY output", {},
                            "cannot read the classifier's outputs"));
  for (int i = 0; i < o.size(); ++i) r.categories.push_back(o.Text(i, 0));
  return std::optional<ClassifierRecord>(std::move(r));
}

StatusOr<std::vector<std::pair<std::string, std::uint64_t>>> SqlMemoryStore::EncoderCounts() const {
  std::lock_guard lock(mu_);
  ORTHONET_ASSIGN_OR_RETURN(
      Rows q, dialect_->Run("SELECT encoder, count(*) FROM views GROUP BY encoder", {},
                            "cannot count views"));
  std::vector<std::pair<std::string, std::uint64_t>> out;
  for (int i = 0; i < q.size(); ++i) out.emplace_back(q.Text(i, 0), q.Count(i, 1));
  std::sort(out.begin(), out.end());
  return out;
}

StatusOr<std::uint64_t> SqlMemoryStore::CountViews() const {
  std::lock_guard lock(mu_);
  ORTHONET_ASSIGN_OR_RETURN(Rows q,
                            dialect_->Run("SELECT count(*) FROM views", {}, "cannot count views"));
  return q.Count(0, 0);
}

}  // namespace orthonet
