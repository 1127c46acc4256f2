#include "app/learned_memory.h"

#include <mutex>

#include "orthonet/core/memory/object_key.h"
#include "orthonet/core/status_macros.h"

namespace orthonet {

StatusOr<std::unique_ptr<LearnedMemory>> LearnedMemory::Load(
    MemoryStore& db, const Encoder& encoder, StoredFrames frames, const CleanupOptions& cleanup,
    const FrameOptions& frame, DistanceKind distance, SearchOptions search,
    std::optional<OpenSetOptions> open_set, unsigned classifier_threads) {
  if (Status s = search.Validate(); !s.ok()) return s;
  if (open_set) {
    if (Status s = open_set->Validate(); !s.ok()) return s;
  }
  const std::string expected = MemoryFingerprint(encoder.fingerprint(), frames, cleanup, frame);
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
  std::unique_ptr<LearnedMemory> memory(new LearnedMemory(db, expected, frames, encoder.dimension(),
                                                          encoder.cue_dimension(), distance, search,
                                                          open_set));
  ORTHONET_ASSIGN_OR_RETURN(const std::uint64_t version,
                            memory->ReadAll(memory->memory_, false, nullptr));
  memory->version_ = version;
  memory->memory_.BuildIndex();
  if (memory->calibration_) memory->calibration_->Refresh(memory->memory_);
  memory->head_ = std::make_unique<ClassifierHead>(
      db, expected, encoder.dimension(), encoder.cue_dimension(), FrameCount(frames),
      ConcatenatedViewSize(encoder), classifier_threads);
  ORTHONET_RETURN_IF_ERROR(memory->head_->Reload());
  return memory;
}

StatusOr<std::uint64_t> LearnedMemory::ReadAll(InstanceMemory& into, bool skip_foreign,
                                               std::size_t* skipped) const {
  if (StatusOr<std::uint64_t> n = db_.CountViews(); n.ok()) into.Reserve(*n);
  Status bad = Status::Ok();
  StatusOr<std::uint64_t> version = db_.ReadSnapshot([&](LoadedView&& v) {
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
    if (Status s = CheckRepresentable(v.descriptor, into.search_options().precision); !s.ok()) {
      bad = Status(s.code(), "view " + std::to_string(v.id) + ": " + s.message());
      return;
    }
    into.Add(v.id, v.category, v.descriptor, ObjectKey(v.object));
  });
  if (!version.ok()) return version.status();
  if (!bad.ok()) return bad;
  return *version;
}

StatusOr<bool> LearnedMemory::Reload() {
  // Read (and index) the memory without holding the lock: a large memory takes long (minutes
  // with the cluster index at 1M views), and recognition goes on meanwhile.
  const std::uint64_t before = version_.load();
  std::size_t dim = 0;
  DistanceKind kind{};
  std::size_t cue = 0;
  SearchOptions options;
  {
    std::shared_lock shared(mu_);
    dim = memory_.dimension();
    cue = memory_.cue_dimension();
    kind = memory_.distance_kind();
    options = memory_.search_options();
  }
  InstanceMemory fresh(dim, kind, options, FrameCount(frames_), cue);
  std::size_t skipped = 0;
  ORTHONET_ASSIGN_OR_RETURN(const std::uint64_t version, ReadAll(fresh, true, &skipped));
  fresh.BuildIndex();
  std::optional<OpenSetCalibration> calibration;  // made from the copy, outside the lock
  if (open_set_) {
    calibration = OpenSetCalibration(*open_set_);
    calibration->Refresh(fresh);
  }
  std::unique_lock exclusive(mu_);
  // A write of ours went in meanwhile and may not be in the copy: read again.
  if (version_.load() != before) return false;
  memory_ = std::move(fresh);
  calibration_ = std::move(calibration);
  skipped_ = skipped;
  // Another process may have trained, renamed or retired the head's outputs.
  ORTHONET_RETURN_IF_ERROR(head_->Reload());
  // Set, not advanced: a replaced memory may be at a lower version than the one it replaced.
  Publish(version);
  return true;
}

void LearnedMemory::Advance(std::uint64_t version) {
  if (version > version_.load()) Publish(version);
}

void LearnedMemory::Publish(std::uint64_t version) {
  version_ = version;
  { std::lock_guard lock(version_mu_); }
  version_changed_.notify_all();
}

StatusOr<std::size_t> LearnedMemory::CatchUp() {
  constexpr std::size_t kBatch = 1000;
  std::size_t applied = 0;
  for (;;) {
    const std::uint64_t from = version_.load();
    ORTHONET_ASSIGN_OR_RETURN(std::vector<MemoryChange> changes, db_.ChangesAfter(from, kBatch));
    if (changes.empty()) {
      // A store behind what we applied holds another memory: a backup restored in place, a
      // promoted standby that missed the last commits. Read it again rather than skip its next
      // changes as seen.
      ORTHONET_ASSIGN_OR_RETURN(const std::uint64_t stored, db_.MemoryVersion());
      if (stored >= from) return applied;
      ORTHONET_ASSIGN_OR_RETURN(bool done, Reload());
      if (done) ++applied;
      continue;
    }
    if (changes.front().version != from + 1) {
      // Not a gap in the log (it has none) but a version we never saw: another memory.
      ORTHONET_ASSIGN_OR_RETURN(bool done, Reload());
      if (done) ++applied;
      continue;
    }
    // Everything that reads the store, before the lock: the views the changes added (as they
    // are now: a view removed or renamed since is dropped or moved by a later change anyway).
    std::vector<std::vector<LoadedView>> added(changes.size());
    bool reload = false;
    for (std::size_t i = 0; i < changes.size(); ++i) {
      if (changes[i].kind == ChangeKind::kReencode) {
        reload = true;
        break;
      }
      if (changes[i].kind == ChangeKind::kViews) {
        ORTHONET_ASSIGN_OR_RETURN(added[i], db_.LoadViews(changes[i].view_ids));
      }
    }
    if (reload) {
      ORTHONET_ASSIGN_OR_RETURN(bool done, Reload());
      if (done) applied += changes.size();
      continue;
    }
    std::unique_lock exclusive(mu_);
    if (version_.load() != from) continue;  // a write of ours went in: read again from there
    const std::size_t values = memory_.dimension() * memory_.frames();
    for (std::size_t i = 0; i < changes.size(); ++i) {
      const MemoryChange& c = changes[i];
      switch (c.kind) {
        case ChangeKind::kViews:
          for (const LoadedView& v : added[i]) {
            // A fleet peer with a float32 memory may store values this one cannot hold.
            if (v.encoder != fingerprint_ || v.descriptor.size() != values ||
                !CheckRepresentable(v.descriptor, memory_.search_options().precision).ok()) {
              ++skipped_;
            } else if (!memory_.HasView(v.id)) {
              memory_.Add(v.id, v.category, v.descriptor, ObjectKey(v.object));
              if (calibration_) calibration_->MarkChanged(v.category);
            }
          }
          break;
        case ChangeKind::kForgetCategory:
          memory_.RemoveCategory(c.category);
          if (calibration_) calibration_->MarkChanged(c.category);
          head_->OnForgotten(c.category);
          break;
        case ChangeKind::kDeleteView:
          for (std::uint64_t id : c.view_ids) memory_.RemoveView(id);
          if (calibration_) calibration_->MarkChanged(c.category);
          break;
        case ChangeKind::kRenameCategory:
          memory_.RenameCategory(c.category, c.target);
          if (calibration_) {
            calibration_->MarkChanged(c.category);
            calibration_->MarkChanged(c.target);
          }
          head_->OnRenamed(c.category, c.target);
          break;
        case ChangeKind::kClassifier:
          ORTHONET_RETURN_IF_ERROR(head_->Reload());
          break;
        case ChangeKind::kReencode:
          break;  // handled above
      }
    }
    if (calibration_) calibration_->Refresh(memory_);
    Advance(changes.back().version);
    applied += changes.size();
  }
}

StatusOr<bool> LearnedMemory::WaitForChange(std::chrono::milliseconds timeout) const {
  return db_.WaitForChange(version_.load(), timeout);
}

std::uint64_t LearnedMemory::version() const { return version_.load(); }

bool LearnedMemory::WaitForVersion(std::uint64_t version,
                                   std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock lock(version_mu_);
  return version_changed_.wait_until(lock, deadline, [&] { return version_.load() >= version; });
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
  for (std::size_t i = 0; i < views.size(); ++i) {
    memory_.Add(r->view_ids[i], category, views[i].descriptor, ObjectKey(views[i].object));
  }
  Recalibrate({category});
  if (r->version == version_.load() + 1) Advance(r->version);
  return r;
}

void LearnedMemory::Recalibrate(std::initializer_list<std::string_view> categories) {
  if (!calibration_) return;
  for (std::string_view c : categories) calibration_->MarkChanged(c);
  calibration_->Refresh(memory_);
}

StatusOr<ForgottenCategory> LearnedMemory::ForgetCategory(std::string_view category) {
  std::unique_lock lock(mu_);
  StatusOr<ForgottenCategory> r = db_.DeleteCategory(category);
  if (r.ok()) {
    memory_.RemoveCategory(category);
    Recalibrate({category});
    head_->OnForgotten(category);
    if (r->version == version_.load() + 1) Advance(r->version);
  }
  return r;
}

StatusOr<DeletedView> LearnedMemory::DeleteView(std::uint64_t view_id) {
  std::unique_lock lock(mu_);
  StatusOr<DeletedView> r = db_.DeleteView(view_id);
  if (r.ok()) {
    memory_.RemoveView(view_id);
    Recalibrate({r->category});
    if (r->version == version_.load() + 1) Advance(r->version);
  }
  return r;
}

StatusOr<RenameResult> LearnedMemory::RenameCategory(std::string_view from, std::string_view to) {
  std::unique_lock lock(mu_);
  StatusOr<RenameResult> r = db_.RenameCategory(from, to);
  if (r.ok()) {
    memory_.RenameCategory(from, to);
    Recalibrate({from, to});
    head_->OnRenamed(from, to);
    if (r->version == version_.load() + 1) Advance(r->version);
  }
  return r;
}

Classification LearnedMemory::Classify(std::span<const float> query, std::size_t top_k,
                                       float unknown_distance, std::size_t neighbours,
                                       VoteRule rule, std::uint64_t* version) const {
  std::shared_lock lock(mu_);
  if (version) *version = version_.load();
  return ClassifyOpenSet(memory_, calibration_ ? &*calibration_ : nullptr, query, top_k,
                         unknown_distance, neighbours, rule);
}

ViewEvidence LearnedMemory::EvidenceOf(std::span<const float> query, std::size_t neighbours) const {
  const std::size_t novelty = calibration_ ? calibration_->neighbours() : neighbours;
  return {memory_.ScoreCategories(query, neighbours, novelty)};
}

Classification LearnedMemory::ClassifyWithEvidence(std::span<const float> query, std::size_t top_k,
                                                   float unknown_distance, std::size_t neighbours,
                                                   VoteRule rule, ViewEvidence* evidence,
                                                   std::uint64_t* version) const {
  std::shared_lock lock(mu_);
  if (version) *version = version_.load();
  const OpenSetCalibration* calibration = calibration_ ? &*calibration_ : nullptr;
  *evidence = EvidenceOf(query, neighbours);
  const bool local_mean = neighbours > 1 && rule == VoteRule::kLocalMean;
  if ((local_mean || neighbours == 1) && memory_.index_lists() == 0) {
    // The fused answer of this one view is ClassifyOpenSet's (track_fusion_test).
    const ViewEvidence* one[] = {evidence};
    TrackFusionOptions options;
    options.rank_by_mean = local_mean;
    return FuseTrack(one, calibration, top_k, unknown_distance, options);
  }
  return ClassifyOpenSet(memory_, calibration, query, top_k, unknown_distance, neighbours, rule);
}

Classification LearnedMemory::ClassifyTrack(std::span<TrackView> views, std::size_t top_k,
                                            float unknown_distance, std::size_t neighbours,
                                            const TrackFusionOptions& options,
                                            std::uint64_t* version) const {
  std::shared_lock lock(mu_);
  const std::uint64_t now = version_.load();
  if (version) *version = now;
  std::vector<const ViewEvidence*> evidence;
  for (TrackView& v : views) {
    if (v.evidence_version != now || v.evidence.categories.empty()) {
      v.evidence = EvidenceOf(v.view->descriptor, neighbours);
      v.evidence_version = now;
    }
    evidence.push_back(&v.evidence);
  }
  return FuseTrack(evidence, calibration_ ? &*calibration_ : nullptr, top_k, unknown_distance,
                   options);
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
