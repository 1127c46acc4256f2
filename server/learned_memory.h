// LearnedMemory: the daemon's one learned memory, kept identical in its store (MemoryStore) and in
// RAM (InstanceMemory). Writes go to disk first, then to RAM, under one exclusive lock, so a reader
// never sees a view that is not committed, and a Teach acknowledged to one client is seen by the
// next Recognize of any client. Reads share the lock.
#pragma once

#include <initializer_list>
#include <memory>
#include <optional>
#include <shared_mutex>
#include <span>
#include <string>
#include <vector>

#include "classifier_head.h"
#include "orthonet/core/encoder.h"
#include "orthonet/core/instance_memory.h"
#include "orthonet/core/open_set.h"
#include "orthonet/storage/memory_store.h"

namespace orthonet {

struct MemoryCounts {
  std::size_t categories = 0;
  std::size_t views = 0;
};

class LearnedMemory {
 public:
  // Loads every stored view. Fails with FAILED_PRECONDITION when the database holds descriptors of
  // another encoder or stored under other frames (MemoryFingerprint: descriptors of different
  // encoders are never compared).
  // `open_set`: the unknown decision calibrated on the memory (open_set.h), refreshed after every
  // change; nullopt: the caller's absolute unknown_distance alone decides.
  // The classifier head stored with the memory is loaded too (classifier_head.h), its
  // predictions on `classifier_threads` threads.
  static StatusOr<std::unique_ptr<LearnedMemory>> Load(
      MemoryStore& db, const Encoder& encoder, StoredFrames frames, DistanceKind distance,
      SearchOptions search = {}, std::optional<OpenSetOptions> open_set = std::nullopt,
      unsigned classifier_threads = 1);

  StatusOr<InsertResult> Store(std::string_view category, ViewSource source,
                               std::span<const NewView> views, std::string_view client,
                               std::string_view request_id);

  // The trained classifier over this memory; edits and reloads below keep it in step.
  ClassifierHead& head() { return *head_; }
  const ClassifierHead& head() const { return *head_; }

  // Operator edits: disk first, then RAM, under the exclusive lock (see Store).
  StatusOr<std::uint64_t> ForgetCategory(std::string_view category);
  StatusOr<DeletedView> DeleteView(std::uint64_t view_id);
  StatusOr<RenameResult> RenameCategory(std::string_view from, std::string_view to);

  // ClassifyOpenSet: the calibrated novelty decides when the memory is calibrated, else
  // unknown_distance (0: never unknown).
  Classification Classify(std::span<const float> query, std::size_t top_k, float unknown_distance,
                          std::size_t neighbours, VoteRule rule) const;
  // The calibrated novelty threshold; 0 when the open set is off or the memory has no category of
  // two views yet.
  float novelty_threshold() const;
  MemoryCounts Counts() const;
  // Under the shared lock: RefreshIfChanged replaces the whole RAM index.
  SearchOptions search_options() const;
  std::size_t descriptor_bytes_per_view() const;
  // Lists of the cluster index (search_index = clusters on a large memory); 0 = exact scan.
  std::size_t index_lists() const;

  // Another process sharing the database file (e.g. a teaching UI's daemon) may commit at any
  // time; SQLite's data_version tells. If it changed since the last load, the RAM index is rebuilt
  // from disk, the cluster index too when there is one: first without the lock (recognition goes
  // on), installed if nothing was committed meanwhile, else read again under the exclusive lock so
  // that no write can slip between, and the classifier head is read again. Returns whether it
  // reloaded. Views of another encoder are skipped (and counted in skipped_views).
  StatusOr<bool> RefreshIfChanged();
  std::size_t skipped_views() const;
  // MemoryFingerprint(encoder, frames): what every view of this memory carries.
  const std::string& fingerprint() const { return fingerprint_; }
  StoredFrames frames() const { return frames_; }

 private:
  LearnedMemory(MemoryStore& db, std::string fingerprint, StoredFrames frames, std::size_t dim,
                DistanceKind distance, SearchOptions search, std::optional<OpenSetOptions> open_set)
      : db_(db),
        fingerprint_(std::move(fingerprint)),
        frames_(frames),
        memory_(dim, distance, search, FrameCount(frames)),
        open_set_(open_set) {
    if (open_set_) calibration_ = OpenSetCalibration(*open_set_);
  }
  // After a change under the exclusive lock: the changed categories' calibration.
  void Recalibrate(std::initializer_list<std::string_view> categories);
  // Fills `into` from disk; views of another fingerprint (encoder or stored frames) are skipped
  // when skip_foreign, else an error.
  Status ReadAll(InstanceMemory& into, bool skip_foreign, std::size_t* skipped) const;

  MemoryStore& db_;
  std::string fingerprint_;
  StoredFrames frames_;
  mutable std::shared_mutex mu_;
  InstanceMemory memory_;
  std::optional<OpenSetOptions> open_set_;
  std::optional<OpenSetCalibration> calibration_;  // kept with memory_, under mu_
  std::int64_t data_version_ = 0;                  // of the last load
  std::uint64_t writes_ = 0;  // our own committed changes, counted under the lock
  std::size_t skipped_ = 0;
  std::unique_ptr<ClassifierHead> head_;
};

}  // namespace orthonet
