// TrackStore: the daemon's tracks, each the recent views of one object a client keeps seeing
// (RecognizeRequest.track_id). In RAM only: a restart forgets them (a track is seconds of one
// robot's attention, not memory). Bounded four ways, so that no client can make it grow without
// end: views per track (the oldest view is dropped), tracks (the least recently seen goes), bytes
// over all tracks (least recently seen go until under the cap; a track alone above it drops its
// oldest views) and age (a track not seen for the TTL is gone). Thread safe.
#pragma once

#include <chrono>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "orthonet/core/memory/track_fusion.h"
#include "orthonet/core/status.h"
#include "orthonet/storage/memory_store.h"

namespace orthonet {

struct TrackLimits {
  std::size_t max_tracks = 1024;
  std::size_t views_per_track = 32;
  std::chrono::seconds ttl{60};
  std::size_t max_bytes = std::size_t{256} << 20;
};

// One view of a track, with its evidence as of a memory version (refreshed when the memory
// changed since).
struct TrackView {
  std::shared_ptr<const NewView> view;
  ViewEvidence evidence;
  std::uint64_t evidence_version = 0;
};

struct TrackUsage {
  std::size_t tracks = 0, views = 0, bytes = 0;
  std::uint64_t evicted = 0, expired = 0;  // since the start
};

class TrackStore {
 public:
  using Clock = std::chrono::steady_clock;
  explicit TrackStore(TrackLimits limits) : limits_(limits) {}

  // Appends a view to the track (created when unknown or expired) and returns the track's views,
  // oldest first; `restarted` is set when the id was held before but had expired.
  std::vector<TrackView> Add(const std::string& track_id, TrackView view, bool* restarted);
  // The track's views, oldest first; NOT_FOUND naming the TTL when it is unknown or expired.
  StatusOr<std::vector<TrackView>> Get(const std::string& track_id);
  // Stores refreshed evidence for the track's views that are still held (matched by view).
  void UpdateEvidence(const std::string& track_id, const std::vector<TrackView>& refreshed);

  TrackUsage Usage();
  const TrackLimits& limits() const { return limits_; }
  // RAM a view holds in a track (its cloud, colours, descriptor and evidence).
  static std::size_t ViewBytes(const TrackView& view);

 private:
  struct Track {
    std::string id;
    std::vector<TrackView> views;
    std::size_t bytes = 0;
    Clock::time_point seen;
  };
  using List = std::list<Track>;
  // Drops expired tracks (they sit at the back: least recently seen), then the least recently
  // seen beyond the count and byte caps, never the most recently seen. Under mu_.
  void Trim();
  void Erase(List::iterator it);

  TrackLimits limits_;
  std::mutex mu_;
  List lru_;  // most recently seen first
  std::unordered_map<std::string, List::iterator> index_;
  // Ids that expired (not evicted) recently, for a clearer NOT_FOUND; bounded like the tracks.
  std::unordered_map<std::string, Clock::time_point> expired_ids_;
  std::size_t bytes_ = 0, views_ = 0;
  std::uint64_t evicted_ = 0, expired_ = 0;
};

// INVALID_ARGUMENT unless `track_id` is 1 to 128 characters of letters, digits and "_-.:/".
Status ValidateTrackId(const std::string& track_id);

}  // namespace orthonet
