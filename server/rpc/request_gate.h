// RequestGate: counts the orthonet.v1 handlers running, so a shutdown can wait for exactly those
// (a Teach in progress still commits and its OK still goes out) and then close idle client
// connections at once instead of waiting out gRPC's shutdown deadline for them.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <optional>

namespace orthonet {

class RequestGate {
 public:
  // Held by one handler while it runs; leaving the scope lets the gate's waiters go on.
  class Pass {
   public:
    explicit Pass(RequestGate* gate) : gate_(gate) {}
    Pass(Pass&& other) noexcept : gate_(other.gate_) { other.gate_ = nullptr; }
    Pass(const Pass&) = delete;
    Pass& operator=(const Pass&) = delete;
    Pass& operator=(Pass&&) = delete;
    ~Pass() {
      if (gate_) gate_->Leave();
    }

   private:
    RequestGate* gate_;
  };

  // A pass for a new handler; none once Close() was called.
  std::optional<Pass> Enter();
  // From now on Enter() refuses; handlers holding a pass run to their end.
  void Close();
  // Waits until no handler holds a pass or `deadline` passes; true if none is left.
  bool WaitIdle(std::chrono::steady_clock::time_point deadline);
  std::size_t in_flight() const;

 private:
  void Leave();

  mutable std::mutex mu_;
  std::condition_variable idle_;
  std::size_t in_flight_ = 0;
  bool closed_ = false;
};

}  // namespace orthonet
