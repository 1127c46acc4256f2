#include "app/recent_views.h"

#include <random>

namespace orthonet {

std::string RandomId() {
  thread_local std::mt19937_64 rng{std::random_device{}()};
  static constexpr char kHex[] = "0123456789abcdef";
  std::string id(32, '0');
  for (int half = 0; half < 2; ++half) {
    std::uint64_t bits = rng();
    for (int i = 0; i < 16; ++i, bits >>= 4)
      id[static_cast<std::size_t>(half * 16 + i)] = kHex[bits & 15];
  }
  return id;
}

std::string RecentViews::Put(std::shared_ptr<const NewView> view) {
  std::string id = RandomId();
  if (capacity_ == 0) return id;
  std::lock_guard lock(mu_);
  lru_.push_front({id, std::move(view), Clock::now()});
  index_[id] = lru_.begin();
  while (lru_.size() > capacity_) {
    index_.erase(lru_.back().id);
    lru_.pop_back();
  }
  return id;
}

std::shared_ptr<const NewView> RecentViews::Get(const std::string& view_id) {
  std::lock_guard lock(mu_);
  auto it = index_.find(view_id);
  if (it == index_.end()) return nullptr;
  if (Clock::now() - it->second->stored > ttl_) {
    lru_.erase(it->second);
    index_.erase(it);
    return nullptr;
  }
  lru_.splice(lru_.begin(), lru_, it->second);
  return it->second->view;
}

}  // namespace orthonet
