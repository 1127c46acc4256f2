// Housekeeping: orthonetd's background threads. One follows the memory's change log: it waits for
// other processes' commits (MemoryStore::WaitForChange: SQLite polled, PostgreSQL notified) and
// replays them (LearnedMemory::CatchUp), and while the store cannot be reached it says so (log,
// health, store_problem) and tries again until it is back. The other pings the systemd watchdog,
// but only after it got the memory's lock, so a deadlocked daemon is restarted. Separate threads,
// so that a long reload (a large memory with its cluster index) does not starve the watchdog.
#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "app/learned_memory.h"

namespace orthonet {

class Housekeeping {
 public:
  // sync_interval: 0 = never follow the change log (how often SQLite looks at it is the store's
  // StoreOptions::change_poll_interval; PostgreSQL wakes the follower at once on a commit).
  // store_state(problem) is called when the store's reachability changes ("" = reachable again).
  Housekeeping(LearnedMemory& memory, std::chrono::milliseconds sync_interval,
               std::optional<std::chrono::microseconds> watchdog,
               std::function<void(const std::string& problem)> store_state = {});
  ~Housekeeping();
  Housekeeping(const Housekeeping&) = delete;
  Housekeeping& operator=(const Housekeeping&) = delete;

 private:
  static constexpr std::chrono::milliseconds kFollowWait{250};
  static constexpr std::chrono::seconds kLogEvery{10};
  // Calls work() every `tick` until the destructor runs.
  void Every(std::chrono::microseconds tick, void (Housekeeping::*work)());
  void Follow();
  bool Stopping();
  void PingWatchdog();

  LearnedMemory& memory_;
  std::chrono::milliseconds sync_interval_;
  std::optional<std::chrono::microseconds> watchdog_;
  std::function<void(const std::string&)> store_state_;
  std::mutex mu_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread sync_thread_, watchdog_thread_;
};

}  // namespace orthonet
