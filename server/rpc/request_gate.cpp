#include "rpc/request_gate.h"

namespace orthonet {

std::optional<RequestGate::Pass> RequestGate::Enter() {
  std::lock_guard lock(mu_);
  if (closed_) return std::nullopt;
  ++in_flight_;
  return std::optional<Pass>(std::in_place, this);
}

void RequestGate::Close() {
  std::lock_guard lock(mu_);
  closed_ = true;
}

bool RequestGate::WaitIdle(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock lock(mu_);
  return idle_.wait_until(lock, deadline, [this] { return in_flight_ == 0; });
}

std::size_t RequestGate::in_flight() const {
  std::lock_guard lock(mu_);
  return in_flight_;
}

void RequestGate::Leave() {
  std::lock_guard lock(mu_);
  if (--in_flight_ == 0) idle_.notify_all();
}

}  // namespace orthonet
