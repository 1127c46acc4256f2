#include "daemon/housekeeping.h"

#include <algorithm>
#include <utility>

#include "app/log.h"
#include "daemon/systemd_notify.h"

namespace orthonet {

Housekeeping::Housekeeping(LearnedMemory& memory, std::chrono::milliseconds sync_interval,
                           std::optional<std::chrono::microseconds> watchdog,
                           std::function<void(const std::string&)> store_state)
    : memory_(memory),
      sync_interval_(sync_interval),
      watchdog_(watchdog),
      store_state_(std::move(store_state)) {
  if (sync_interval_.count() > 0) sync_thread_ = std::thread([this] { Follow(); });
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

bool Housekeeping::Stopping() {
  std::lock_guard lock(mu_);
  return stop_;
}

void Housekeeping::Follow() {
  std::string down;  // the problem while the store cannot be reached
  // Other daemons' writes are logged in summary, at most once per kLogEvery: a fleet teaching
  // all day would otherwise write a line per Teach into every daemon's journal.
  std::size_t unlogged = 0;
  auto logged = std::chrono::steady_clock::now() - kLogEvery;
  while (!Stopping()) {
    // Short waits: a stop is noticed between two of them.
    StatusOr<bool> changed = memory_.WaitForChange(kFollowWait);
    StatusOr<std::size_t> applied =
        changed.ok() && *changed ? memory_.CatchUp() : StatusOr<std::size_t>(std::size_t{0});
    const Status problem = !changed.ok() ? changed.status() : applied.status();
    if (!problem.ok()) {
      if (down.empty()) {
        log::Error("cannot follow the memory's change log: " + problem.message());
        if (store_state_) store_state_(problem.message());
      }
      down = problem.message();
      // Not in a tight loop while the server is away; a stop still ends the wait.
      std::unique_lock lock(mu_);
      wake_.wait_for(lock, std::max(sync_interval_, std::chrono::milliseconds(500)),
                     [this] { return stop_; });
      continue;
    }
    if (!down.empty()) {
      down.clear();
      // Commits made while the feed was away are in the log: read them now.
      StatusOr<std::size_t> caught = memory_.CatchUp();
      log::Info("the memory's store is reachable again; caught up " +
                std::to_string(caught.ok() ? *caught + *applied : *applied) +
                " changes, serving memory version " + std::to_string(memory_.version()));
      if (store_state_) store_state_("");
    }
    unlogged += *applied;
    if (unlogged > 0 && std::chrono::steady_clock::now() - logged >= kLogEvery) {
      const MemoryCounts c = memory_.Counts();
      logged = std::chrono::steady_clock::now();
      log::Info("followed the change log: " + std::to_string(std::exchange(unlogged, 0)) +
                " changes applied (other processes' writes, or a head this one trained), "
                "memory version " +
                std::to_string(memory_.version()) + ", " + std::to_string(c.categories) +
                " categories, " + std::to_string(c.views) + " views" +
                (memory_.skipped_views() ? " (" + std::to_string(memory_.skipped_views()) +
                                               " views of another encoder ignored)"
                                         : ""));
    }
  }
}

void Housekeeping::PingWatchdog() {
  (void)memory_.Counts();  // takes the memory's lock: proves it is not stuck
  systemd::NotifyWatchdog();
}

}  // namespace orthonet
