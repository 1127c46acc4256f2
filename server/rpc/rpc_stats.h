// RpcStats: per-method call counts, status codes and latency percentiles since start-up, for the
// GetStats RPC. Latencies go into log-spaced buckets (each 25% wider than the last, 10 us to
// ~100 s), so a percentile is reported as its bucket's upper bound: at most 25% high.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace orthonet {

struct MethodStats {
  std::string method;
  std::uint64_t calls = 0;
  std::uint64_t errors = 0;  // calls that did not end OK
  std::map<std::string, std::uint64_t> status_codes;
  double mean_ms = 0, p50_ms = 0, p90_ms = 0, p99_ms = 0, max_ms = 0;
};

class RpcStats {
 public:
  RpcStats();
  void Record(std::string_view method, std::string_view status_code, double ms);
  // Sorted by method name.
  std::vector<MethodStats> Snapshot() const;
  double uptime_seconds() const;

 private:
  struct Entry {
    std::uint64_t calls = 0, errors = 0;
    std::map<std::string, std::uint64_t, std::less<>> codes;
    std::vector<std::uint64_t> buckets;
    double sum_ms = 0, max_ms = 0;
  };
  mutable std::mutex mu_;
  std::map<std::string, Entry, std::less<>> methods_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace orthonet
