#include "app/track_store.h"

#include <algorithm>

namespace orthonet {

Status ValidateTrackId(const std::string& track_id) {
  if (track_id.empty() || track_id.size() > 128) {
    return InvalidArgument("track_id must be 1 to 128 characters (it has " +
                           std::to_string(track_id.size()) + ")");
  }
  for (char c : track_id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.' || c == ':' || c == '/';
    if (!ok) {
      return InvalidArgument("track_id may hold letters, digits and \"_-.:/\" only; '" + track_id +
                             "' does not");
    }
  }
  return Status::Ok();
}

std::size_t TrackStore::ViewBytes(const TrackView& v) {
  std::size_t bytes = sizeof(TrackView) + sizeof(NewView);
  if (v.view) {
    bytes += v.view->descriptor.capacity() * sizeof(float) +
             v.view->xyz.capacity() * sizeof(float) + v.view->rgb.capacity() +
             v.view->frame_id.capacity();
  }
  for (const CategoryScore& c : v.evidence.categories) {
    bytes += sizeof(CategoryScore) + c.category.capacity();
  }
  return bytes;
}

void TrackStore::Erase(List::iterator it) {
  bytes_ -= it->bytes;
  views_ -= it->views.size();
  index_.erase(it->id);
  lru_.erase(it);
}

void TrackStore::Trim() {
  const Clock::time_point now = Clock::now();
  while (!lru_.empty() && now - lru_.back().seen > limits_.ttl) {
    expired_ids_[lru_.back().id] = now;
    ++expired_;
    Erase(std::prev(lru_.end()));
  }
  // The most recently seen track stays (Add keeps it within the byte cap on its own).
  while (lru_.size() > 1 && (lru_.size() > limits_.max_tracks || bytes_ > limits_.max_bytes)) {
    ++evicted_;
    Erase(std::prev(lru_.end()));
  }
  // Expired ids are remembered for one TTL and at most as many as there may be tracks.
  for (auto it = expired_ids_.begin(); it != expired_ids_.end();) {
    it = now - it->second > limits_.ttl ? expired_ids_.erase(it) : std::next(it);
  }
  if (expired_ids_.size() > limits_.max_tracks) expired_ids_.clear();
}

std::vector<TrackView> TrackStore::Add(const std::string& track_id, TrackView view,
                                       bool* restarted) {
  std::lock_guard lock(mu_);
  Trim();
  auto it = index_.find(track_id);
  if (restarted) *restarted = it == index_.end() && expired_ids_.count(track_id) != 0;
  if (it == index_.end()) {
    lru_.push_front({track_id, {}, 0, Clock::now()});
    it = index_.emplace(track_id, lru_.begin()).first;
    expired_ids_.erase(track_id);
  } else {
    lru_.splice(lru_.begin(), lru_, it->second);
  }
  Track& track = *it->second;
  track.seen = Clock::now();
  const std::size_t add = ViewBytes(view);
  track.views.push_back(std::move(view));
  track.bytes += add;
  bytes_ += add;
  ++views_;
  while (track.views.size() > std::max<std::size_t>(limits_.views_per_track, 1) ||
         (track.views.size() > 1 && track.bytes > limits_.max_bytes)) {
    const std::size_t drop = ViewBytes(track.views.front());
    track.views.erase(track.views.begin());
    track.bytes -= drop;
    bytes_ -= drop;
    --views_;
  }
  std::vector<TrackView> out = track.views;
  Trim();
  return out;
}

StatusOr<std::vector<TrackView>> TrackStore::Get(const std::string& track_id) {
  std::lock_guard lock(mu_);
  Trim();
  auto it = index_.find(track_id);
  if (it == index_.end()) {
    const bool expired = expired_ids_.count(track_id) != 0;
    return NotFound("track_id '" + track_id + "' " +
                    (expired ? "expired: it was not seen for track_ttl_seconds (" +
                                   std::to_string(limits_.ttl.count()) + " s)"
                             : "is unknown to this daemon (tracks live in its RAM: a restart, "
                               "another daemon or an eviction of the least recently seen "
                               "forgets them)") +
                    "; recognize the object with the track_id again, then teach (nothing was "
                    "stored)");
  }
  return it->second->views;
}

void TrackStore::UpdateEvidence(const std::string& track_id,
                                const std::vector<TrackView>& refreshed) {
  std::lock_guard lock(mu_);
  auto it = index_.find(track_id);
  if (it == index_.end()) return;
  Track& track = *it->second;
  for (TrackView& held : track.views) {
    for (const TrackView& r : refreshed) {
      if (r.view != held.view || r.evidence_version <= held.evidence_version) continue;
      const std::size_t before = ViewBytes(held);
      held.evidence = r.evidence;
      held.evidence_version = r.evidence_version;
      const std::size_t after = ViewBytes(held);
      track.bytes = track.bytes - before + after;
      bytes_ = bytes_ - before + after;
    }
  }
}

TrackUsage TrackStore::Usage() {
  std::lock_guard lock(mu_);
  Trim();
  return {lru_.size(), views_, bytes_, evicted_, expired_};
}

}  // namespace orthonet
