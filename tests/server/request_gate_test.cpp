// The gate the daemon's shutdown waits on: it must count exactly the handlers that hold a pass
// and let nothing new in once closed.
#include "rpc/request_gate.h"

#include <gtest/gtest.h>

#include <thread>

namespace orthonet {
namespace {

using std::chrono::milliseconds;
using std::chrono::steady_clock;

TEST(RequestGate, CountsPassesAndIsIdleWhenAllLeft) {
  RequestGate gate;
  EXPECT_TRUE(gate.WaitIdle(steady_clock::now()));
  {
    auto a = gate.Enter();
    auto b = gate.Enter();
    ASSERT_TRUE(a && b);
    EXPECT_EQ(gate.in_flight(), 2u);
    EXPECT_FALSE(gate.WaitIdle(steady_clock::now() + milliseconds(10)));
    auto moved = std::move(*a);  // a moved-from pass does not count twice
    a.reset();
    EXPECT_EQ(gate.in_flight(), 2u);
  }
  EXPECT_EQ(gate.in_flight(), 0u);
  EXPECT_TRUE(gate.WaitIdle(steady_clock::now()));
}

TEST(RequestGate, ClosedGateRefusesNewHandlersButWaitsForRunningOnes) {
  RequestGate gate;
  auto running = gate.Enter();
  ASSERT_TRUE(running);
  gate.Close();
  EXPECT_FALSE(gate.Enter().has_value());
  EXPECT_EQ(gate.in_flight(), 1u);
  std::thread finisher([p = std::move(*running)]() mutable {
    std::this_thread::sleep_for(milliseconds(50));
    RequestGate::Pass done = std::move(p);
  });
  running.reset();
  // Returns when the handler leaves, not at the (far) deadline.
  EXPECT_TRUE(gate.WaitIdle(steady_clock::now() + std::chrono::seconds(60)));
  EXPECT_EQ(gate.in_flight(), 0u);
  finisher.join();
  EXPECT_FALSE(gate.Enter().has_value());
}

}  // namespace
}  // namespace orthonet
