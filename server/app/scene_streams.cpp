#include "app/scene_streams.h"

namespace orthonet {

std::vector<std::string> SceneStreams::Associate(const std::string& stream_id,
                                                 std::span<const WorldBox> objects) {
  std::lock_guard lock(mu_);
  const Clock::time_point now = Clock::now();
  while (!lru_.empty() && now - lru_.back().seen > limits_.ttl) {
    index_.erase(lru_.back().id);
    lru_.pop_back();
  }
  auto it = index_.find(stream_id);
  if (it == index_.end()) {
    lru_.push_front({stream_id, {}, 1, now});
    it = index_.emplace(stream_id, lru_.begin()).first;
    while (lru_.size() > std::max<std::size_t>(limits_.max_streams, 1)) {
      index_.erase(lru_.back().id);
      lru_.pop_back();
    }
  } else {
    lru_.splice(lru_.begin(), lru_, it->second);
  }
  Stream& stream = *it->second;
  stream.seen = now;

  std::vector<WorldBox> followed;
  for (const Followed& f : stream.objects) followed.push_back(f.box);
  const std::vector<std::optional<std::size_t>> match =
      AssociateBoxes(followed, objects, limits_.gate);
  std::vector<bool> seen(stream.objects.size(), false);
  std::vector<std::string> ids(objects.size());
  std::vector<Followed> fresh;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (match[i]) {
      Followed& f = stream.objects[*match[i]];
      f.box = objects[i];
      f.missed = 0;
      seen[*match[i]] = true;
      ids[i] = f.track_id;
    } else {
      ids[i] = stream.id + "/" + std::to_string(stream.next++);
      fresh.push_back({ids[i], objects[i], 0});
    }
  }
  std::vector<Followed> kept;
  for (std::size_t t = 0; t < stream.objects.size(); ++t) {
    if (!seen[t] && ++stream.objects[t].missed > limits_.max_missed) continue;
    kept.push_back(std::move(stream.objects[t]));
  }
  kept.insert(kept.end(), fresh.begin(), fresh.end());
  stream.objects = std::move(kept);
  return ids;
}

std::size_t SceneStreams::streams() {
  std::lock_guard lock(mu_);
  return lru_.size();
}

}  // namespace orthonet
