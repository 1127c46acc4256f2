// LearnedMemory: the daemon's one learned memory, kept identical in its store (MemoryStore) and in
// RAM (InstanceMemory). Writes go to disk first, then to RAM, under one exclusive lock, so a reader
// never sees a view that is not committed, and a Teach acknowledged to one client is seen by the
// next Recognize of any client. Reads share the lock. Other processes' writes arrive through the
// store's change log (CatchUp): RAM is the memory as of version(), a prefix of that log.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <initializer_list>
#include <memory>
#include <optional>
#include <shared_mutex>
#include <span>
#include <string>
#include <vector>

#include "app/classifier_head.h"
#include "app/track_store.h"
#include "orthonet/core/encoders/encoder.h"
#include "orthonet/core/geometry/stored_frames.h"
#include "orthonet/core/memory/instance_memory.h"
#include "orthonet/core/memory/open_set.h"
#include "orthonet/storage/memory_store.h"

namespace orthonet {

struct MemoryCounts {
  std::size_t categories = 0;
  std::size_t views = 0;
};

class LearnedMemory {
 public:
  // Loads every stored view. Fails with FAILED_PRECONDITION when the database holds descriptors of
  // another encoder, stored under other frames or cleaned with other smoothing (MemoryFingerprint:
  // descriptors made in different ways are never compared).
  // `open_set`: the unknown decision calibrated on the memory (open_set.h), refreshed after every
  // change; nullopt: the caller's absolute unknown_distance alone decides.
  // The classifier head stored with the memory is loaded too (classifier_head.h), its
  // predictions on `classifier_threads` threads.
  static StatusOr<std::unique_ptr<LearnedMemory>> Load(
      MemoryStore& db, const Encoder& encoder, StoredFrames frames, const CleanupOptions& cleanup,
      const FrameOptions& frame, DistanceKind distance, SearchOptions search = {},
      std::optional<OpenSetOptions> open_set = std::nullopt, unsigned classifier_threads = 1);

  StatusOr<InsertResult> Store(std::string_view category, ViewSource source,
                               std::span<const NewView> views, std::string_view client,
                               std::string_view request_id);

  // The trained classifier over this memory; edits and reloads below keep it in step.
  ClassifierHead& head() { return *head_; }
  const ClassifierHead& head() const { return *head_; }

  // Operator edits: disk first, then RAM, under the exclusive lock (see Store).
  StatusOr<ForgottenCategory> ForgetCategory(std::string_view category);
  StatusOr<DeletedView> DeleteView(std::uint64_t view_id);
  StatusOr<RenameResult> RenameCategory(std::string_view from, std::string_view to);

  // ClassifyOpenSet: the calibrated novelty decides when the memory is calibrated, else
  // unknown_distance (0: never unknown). `version`: set to the memory version it classified on.
  Classification Classify(std::span<const float> query, std::size_t top_k, float unknown_distance,
                          std::size_t neighbours, VoteRule rule,
                          std::uint64_t* version = nullptr) const;
  // Classify, and the query's evidence for a track (ScoreCategories, as ClassifyTrack takes it)
  // on the same memory version. One scan gives both where the single answer is the fused answer
  // of one view (the local mean or the nearest view decides, exact search); else two.
  Classification ClassifyWithEvidence(std::span<const float> query, std::size_t top_k,
                                      float unknown_distance, std::size_t neighbours, VoteRule rule,
                                      ViewEvidence* evidence, std::uint64_t* version) const;
  // A track's answer (FuseTrack, with this memory's calibration; none when the open set is off)
  // on one memory version: the views whose evidence is of another version are scored again
  // first (InstanceMemory::ScoreCategories, ranked over `neighbours`, the novelty over the
  // calibration's), and their evidence updated in `views`.
  Classification ClassifyTrack(std::span<TrackView> views, std::size_t top_k,
                               float unknown_distance, std::size_t neighbours,
                               const TrackFusionOptions& options,
                               std::uint64_t* version = nullptr) const;
  // The calibrated novelty threshold; 0 when the open set is off or the memory has no category of
  // two views yet.
  float novelty_threshold() const;
  MemoryCounts Counts() const;
  // Under the shared lock: RefreshIfChanged replaces the whole RAM index.
  SearchOptions search_options() const;
  std::size_t descriptor_bytes_per_view() const;
  // Lists of the cluster index (search_index = clusters on a large memory); 0 = exact scan.
  std::size_t index_lists() const;

  // Another process sharing the memory (a teaching UI's daemon on the same file, the other
  // daemons of a fleet on PostgreSQL) may commit at any time. CatchUp replays the store's change
  // log after version(): the changes and the views they added are read without the lock
  // (recognition goes on), then applied in order under the exclusive lock. A re-encoding (or an
  // imported copy) reads the whole memory again, the cluster index too. Views of another encoder
  // are skipped (and counted in skipped_views). Returns how many changes it applied.
  StatusOr<std::size_t> CatchUp();
  // Blocks until the store may hold changes after version() (MemoryStore::WaitForChange).
  StatusOr<bool> WaitForChange(std::chrono::milliseconds timeout) const;
  // The memory version RAM reflects: every change of the log up to it is applied.
  std::uint64_t version() const;
  // Waits until version() >= `version` or the deadline; returns whether it got there.
  bool WaitForVersion(std::uint64_t version, std::chrono::steady_clock::time_point deadline) const;
  std::size_t skipped_views() const;
  MemoryStore& store() const { return db_; }
  // MemoryFingerprint(encoder, frames): what every view of this memory carries.
  const std::string& fingerprint() const { return fingerprint_; }
  StoredFrames frames() const { return frames_; }

 private:
  LearnedMemory(MemoryStore& db, std::string fingerprint, StoredFrames frames, std::size_t dim,
                std::size_t cue_dim, DistanceKind distance, SearchOptions search,
                std::optional<OpenSetOptions> open_set)
      : db_(db),
        fingerprint_(std::move(fingerprint)),
        frames_(frames),
        memory_(dim, distance, search, FrameCount(frames), cue_dim),
        open_set_(open_set) {
    if (open_set_) calibration_ = OpenSetCalibration(*open_set_);
  }
  // A track's view of `query` (under the shared lock): every category scored, ranked over
  // `neighbours` and the novelty over the calibration's.
  ViewEvidence EvidenceOf(std::span<const float> query, std::size_t neighbours) const;
  // After a change under the exclusive lock: the changed categories' calibration.
  void Recalibrate(std::initializer_list<std::string_view> categories);
  // Fills `into` from disk and returns the version it read; views of another fingerprint
  // (encoder or stored frames) are skipped when skip_foreign, else an error.
  StatusOr<std::uint64_t> ReadAll(InstanceMemory& into, bool skip_foreign,
                                  std::size_t* skipped) const;
  // Reads the whole memory again (without the lock) and installs it if nothing was applied
  // meanwhile; false when something was (the caller tries again).
  StatusOr<bool> Reload();
  // After our own write of `version` under the exclusive lock: version() moves only when that
  // write was the next change of the log; else CatchUp applies the ones between (and this one
  // again: every change applies idempotently in order).
  void Advance(std::uint64_t version);
  // Sets version() and wakes WaitForVersion (under the exclusive lock).
  void Publish(std::uint64_t version);

  MemoryStore& db_;
  std::string fingerprint_;
  StoredFrames frames_;
  mutable std::shared_mutex mu_;
  InstanceMemory memory_;
  std::optional<OpenSetOptions> open_set_;
  std::optional<OpenSetCalibration> calibration_;  // kept with memory_, under mu_
  std::atomic<std::uint64_t> version_{0};          // written under mu_ (exclusive)
  mutable std::mutex version_mu_;                  // with version_changed_: WaitForVersion
  mutable std::condition_variable version_changed_;
  std::size_t skipped_ = 0;
  std::unique_ptr<ClassifierHead> head_;
};

}  // namespace orthonet
