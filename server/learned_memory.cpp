#include "learned_memory.h"

#include <mutex>

#include "orthonet/core/status_macros.h"

namespace orthonet {

StatusOr<std::unique_ptr<LearnedMemory>> LearnedMemory::Load(
    MemoryStore& db, const Encoder& encoder, StoredFrames frames, DistanceKind distance,
    SearchOptions search, std::optional<OpenSetOptions> open_set, unsigned classifier_threads) {
  const std::string expected = MemoryFingerprint(encoder.fingerprint(), frames);
  StatusOr<std::vector<std::pair<std::string, std::uint64_t>>> counts = db.EncoderCounts();
  if (!counts.ok()) return counts.status();
  for (const auto& [fingerprint, n] : *counts) {
    if (fingerprint != expected) {
      return FailedPrecondition(
          db.path() + " holds " + std::to_string(n) + " views encoded with '" + fingerprint +
          "' but this daemon is configured with '" + expected +
          "'; start it with the settings that wrote the memory, re-encode the memory with "
          "--reencode, or use a new database file");
    }
  }
  std::unique_ptr<LearnedMemory> memory(
      new LearnedMemory(db, expected, frames, encoder.dimension(), distance, search, open_set));
  StatusOr<std::int64_t> version = db.DataVersion();
  if (!version.ok()) return version.status();
  memory->data_version_ = *version;
  ORTHONET_RETURN_IF_ERROR(memory->ReadAll(memory->memory_, false, nullptr));
  memory->memory_.BuildIndex();
  if (memory->calibration_) memory->calibration_->Refresh(memory->memory_);
  memory->head_ =
      std::make_unique<ClassifierHead>(db, expected, encoder.dimension(), FrameCount(frames),
                                       ConcatenatedViewSize(encoder), classifier_threads);
  ORTHONET_RETURN_IF_ERROR(memory->head_->Reload());
  return memory;
}

Status LearnedMemory::ReadAll(InstanceMemory& into, bool skip_foreign, std::size_t* skipped) const {
  if (StatusOr<std::uint64_t> n = db_.CountViews(); n.ok()) into.Reserve(*n);
  Status bad = Status::Ok();
  Status s = db_.ForEachView([&](LoadedView&& v) {
    if (!bad.ok()) return;
    const std::size_t values = into.dimension() * into.frames();
    if (v.encoder != fingerprint_ || v.descriptor.size() != values) {
      if (skip_foreign && skipped) {
        ++*skipped;
        return;
      }
      bad = FailedPrecondition("view " + std::to_string(v.id) + " has a descriptor of " +
                               std::to_string(v.descriptor.size()) + " values by '" + v.encoder +
                               "', expected " + std::to_string(values) + " by '" + fingerprint_ +
                               "'");
      return;
    }
    into.Add(v.id, v.category, v.descriptor);
  });
  if (!s.ok()) return s;
  return bad;
}

StatusOr<bool> LearnedMemory::RefreshIfChanged() {
  // Read (and index) the memory without holding the lock: a large memory takes long (minutes
  // with the cluster index at 1M views), and recognition goes on meanwhile. The copy is installed
  // only if nothing was committed while it was read, by us (writes_) or by another process
  // (data_version); after three such misses it is read under the exclusive lock, so that no
  // write can slip between.
  for (int attempt = 0;; ++attempt) {
    const bool locked_read = attempt == 3;
    std::unique_lock exclusive(mu_, std::defer_lock);
    if (locked_read) exclusive.lock();
    StatusOr<std::int64_t> version = db_.DataVersion();
    if (!version.ok()) return version.status();
    std::uint64_t writes = 0;
    std::size_t dim = 0;
    DistanceKind kind{};
    SearchOptions options;
    {
      std::shared_lock shared(mu_, std::defer_lock);
      if (!locked_read) shared.lock();
      if (*version == data_version_) return false;
      writes = writes_;
      dim = memory_.dimension();
      kind = memory_.distance_kind();
      options = memory_.search_options();
    }
    InstanceMemory fresh(dim, kind, options, FrameCount(frames_));
    std::size_t skipped = 0;
    ORTHONET_RETURN_IF_ERROR(ReadAll(fresh, true, &skipped));
    fresh.BuildIndex();
    std::optional<OpenSetCalibration> calibration;  // made from the copy, outside the lock
    if (open_set_) {
      calibration = OpenSetCalibration(*open_set_);
      calibration->Refresh(fresh);
    }
    if (!locked_read) {
      exclusive.lock();
      StatusOr<std::int64_t> now = db_.DataVersion();
      if (!now.ok()) return now.status();
      if (*now != *version || writes_ != writes) continue;  // something slipped in: again
    }
    memory_ = std::move(fresh);
    calibration_ = std::move(calibration);
    data_version_ = *version;
    skipped_ = skipped;
    // Another process may have trained, renamed or retired the head's outputs.
    ORTHONET_RETURN_IF_ERROR(head_->Reload());
    return true;
  }
}

std::size_t LearnedMemory::skipped_views() const {
  std::shared_lock lock(mu_);
  return skipped_;
}

StatusOr<InsertResult> LearnedMemory::Store(std::string_view category, ViewSource source,
                                            std::span<const NewView> views, std::string_view client,
                                            std::string_view request_id) {
  std::unique_lock lock(mu_);
  StatusOr<InsertResult> r =
      db_.InsertViews(category, source, fingerprint_, views, client, request_id);
  if (!r.ok() || r->replayed) return r;
  ++writes_;
  for (std::size_t i = 0; i < views.size(); ++i) {
    memory_.Add(r->view_ids[i], category, views[i].descriptor);
  }
  Recalibrate({category});
  return r;
}

void LearnedMemory::Recalibrate(std::initializer_list<std::string_view> categories) {
  if (!calibration_) return;
  for (std::string_view c : categories) calibration_->MarkChanged(c);
  calibration_->Refresh(memory_);
}

StatusOr<std::uint64_t> LearnedMemory::ForgetCategory(std::string_view category) {
  std::unique_lock lock(mu_);
  StatusOr<std::uint64_t> r = db_.DeleteCategory(category);
  if (r.ok()) {
    ++writes_;
    memory_.RemoveCategory(category);
    Recalibrate({category});
    head_->OnForgotten(category);
  }
  return r;
}

StatusOr<DeletedView> LearnedMemory::DeleteView(std::uint64_t view_id) {
  std::unique_lock lock(mu_);
  StatusOr<DeletedView> r = db_.DeleteView(view_id);
  if (r.ok()) {
    ++writes_;
    memory_.RemoveView(view_id);
    Recalibrate({r->category});
  }
  return r;
}

StatusOr<RenameResult> LearnedMemory::RenameCategory(std::string_view from, std::string_view to) {
  std::unique_lock lock(mu_);
  StatusOr<RenameResult> r = db_.RenameCategory(from, to);
  if (r.ok()) {
    ++writes_;
    memory_.RenameCategory(from, to);
    Recalibrate({from, to});
    head_->OnRenamed(from, to);
  }
  return r;
}

Classification LearnedMemory::Classify(std::span<const float> query, std::size_t top_k,
                                       float unknown_distance, std::size_t neighbours,
                                       VoteRule rule) const {
  std::shared_lock lock(mu_);
  return ClassifyOpenSet(memory_, calibration_ ? &*calibration_ : nullptr, query, top_k,
                         unknown_distance, neighbours, rule);
}

float LearnedMemory::novelty_threshold() const {
  std::shared_lock lock(mu_);
  return calibration_ ? calibration_->threshold() : 0.0f;
}

SearchOptions LearnedMemory::search_options() const {
  std::shared_lock lock(mu_);
  return memory_.search_options();
}

std::size_t LearnedMemory::index_lists() const {
  std::shared_lock lock(mu_);
  return memory_.index_lists();
}

std::size_t LearnedMemory::descriptor_bytes_per_view() const {
  std::shared_lock lock(mu_);
  return memory_.descriptor_bytes_per_view();
}

MemoryCounts LearnedMemory::Counts() const {
  std::shared_lock lock(mu_);
  return {memory_.num_categories(), memory_.num_views()};
}

}  // namespace orthonet
