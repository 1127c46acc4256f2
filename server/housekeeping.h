// Housekeeping: orthonetd's background threads. One picks up what other processes sharing the
// database file committed (LearnedMemory::RefreshIfChanged); the other pings the systemd watchdog,
// but only after it got the memory's lock, so a deadlocked daemon is restarted. Separate threads,
// so that a long reload (a large memory with its cluster index) does not starve the watchdog.
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <thread>

#include "learned_memory.h"

namespace orthonet {

class Housekeeping {
 public:
  // sync_interval: how often to check the database for other writers (0 = never).
  Housekeeping(LearnedMemory& memory, std::chrono::milliseconds sync_interval,
               std::optional<std::chrono::microseconds> watchdog);
  ~Housekeeping();
  Housekeeping(const Housekeeping&) = delete;
  Housekeeping& operator=(const Housekeeping&) = delete;

 private:
  // Calls work() every `tick` until the destructor runs.
  void Every(std::chrono::microseconds tick, void (Housekeeping::*work)());
  void Sync();
  void PingWatchdog();

  LearnedMemory& memory_;
  std::chrono::milliseconds sync_interval_;
  std::optional<std::chrono::microseconds> watchdog_;
  std::mutex mu_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread sync_thread_, watchdog_thread_;
};

}  // namespace orthonet
