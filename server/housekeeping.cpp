#include "housekeeping.h"

#include "rpc_log.h"
#include "systemd_notify.h"

namespace orthonet {

Housekeeping::Housekeeping(LearnedMemory& memory, std::chrono::milliseconds sync_interval,
                           std::optional<std::chrono::microseconds> watchdog)
    : memory_(memory), sync_interval_(sync_interval), watchdog_(watchdog) {
  if (sync_interval_.count() > 0) {
    sync_thread_ = std::thread([this] { Every(sync_interval_, &Housekeeping::Sync); });
  }
  // Twice per watchdog period.
  if (watchdog_) {
    watchdog_thread_ = std::thread([this] { Every(*watchdog_ / 2, &Housekeeping::PingWatchdog); });
  }
}

Housekeeping::~Housekeeping() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  if (sync_thread_.joinable()) sync_thread_.join();
  if (watchdog_thread_.joinable()) watchdog_thread_.join();
}

void Housekeeping::Every(std::chrono::microseconds tick, void (Housekeeping::*work)()) {
  std::unique_lock lock(mu_);
  while (!wake_.wait_for(lock, tick, [this] { return stop_; })) {
    lock.unlock();
    (this->*work)();
    lock.lock();
  }
}

void Housekeeping::Sync() {
  StatusOr<bool> reloaded = memory_.RefreshIfChanged();
  if (!reloaded.ok()) {
    log::Error("cannot pick up changes from other processes: " + reloaded.status().message());
  } else if (*reloaded) {
    const MemoryCounts c = memory_.Counts();
    log::Info("memory reloaded after another process wrote the database: " +
              std::to_string(c.categories) + " categories, " + std::to_string(c.views) + " views" +
              (memory_.skipped_views() ? " (" + std::to_string(memory_.skipped_views()) +
                                             " views of another encoder ignored)"
                                       : ""));
  }
}

void Housekeeping::PingWatchdog() {
  (void)memory_.Counts();  // takes the memory's lock: proves it is not stuck
  systemd::NotifyWatchdog();
}

}  // namespace orthonet
