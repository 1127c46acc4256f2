// RecentViews: the views of recent Recognize calls, so that a Correct can refer to one by view_id
// instead of resending the cloud. Bounded in count (least recently used goes first) and in age.
// Thread safe.
#pragma once

#include <chrono>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>

#include "orthonet/storage/memory_store.h"

namespace orthonet {

// A new random, unguessable id: 32 hex digits.
std::string RandomId();

class RecentViews {
 public:
  using Clock = std::chrono::steady_clock;
  RecentViews(std::size_t capacity, std::chrono::seconds ttl) : capacity_(capacity), ttl_(ttl) {}

  // Stores a view and returns its new id (random, unguessable, 32 hex digits).
  std::string Put(std::shared_ptr<const NewView> view);
  // The view, unless unknown or expired.
  std::shared_ptr<const NewView> Get(const std::string& view_id);
  std::size_t capacity() const { return capacity_; }
  std::chrono::seconds ttl() const { return ttl_; }

 private:
  struct Entry {
    std::string id;
    std::shared_ptr<const NewView> view;
    Clock::time_point stored;
  };
  std::size_t capacity_;
  std::chrono::seconds ttl_;
  std::mutex mu_;
  std::list<Entry> lru_;  // most recent first
  std::unordered_map<std::string, std::list<Entry>::iterator> index_;
};

}  // namespace orthonet
