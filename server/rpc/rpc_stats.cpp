#include "rpc/rpc_stats.h"

#include <algorithm>
#include <cmath>

namespace orthonet {
namespace {

constexpr double kFirstBucketMs = 0.01;
constexpr double kGrowth = 1.25;
constexpr std::size_t kBuckets = 75;  // 0.01 ms * 1.25^74 ~ 150 s

std::size_t BucketOf(double ms) {
  if (ms <= kFirstBucketMs) return 0;
  const auto b =
      static_cast<std::size_t>(std::ceil(std::log(ms / kFirstBucketMs) / std::log(kGrowth)));
  return std::min(b, kBuckets - 1);
}

double UpperBound(std::size_t bucket) { return kFirstBucketMs * std::pow(kGrowth, bucket); }

}  // namespace

RpcStats::RpcStats() : start_(std::chrono::steady_clock::now()) {}

void RpcStats::Record(std::string_view method, std::string_view status_code, double ms) {
  std::lock_guard lock(mu_);
  auto it = methods_.find(method);
  if (it == methods_.end()) it = methods_.emplace(std::string(method), Entry{}).first;
  Entry& e = it->second;
  if (e.buckets.empty()) e.buckets.assign(kBuckets, 0);
  ++e.calls;
  if (status_code != "OK") ++e.errors;
  auto c = e.codes.find(status_code);
  if (c == e.codes.end()) c = e.codes.emplace(std::string(status_code), 0).first;
  ++c->second;
  ++e.buckets[BucketOf(ms)];
  e.sum_ms += ms;
  e.max_ms = std::max(e.max_ms, ms);
}

std::vector<MethodStats> RpcStats::Snapshot() const {
  std::lock_guard lock(mu_);
  std::vector<MethodStats> out;
  for (const auto& [name, e] : methods_) {
    MethodStats m;
    m.method = name;
    m.calls = e.calls;
    m.errors = e.errors;
    m.status_codes.insert(e.codes.begin(), e.codes.end());
    m.mean_ms = e.calls ? e.sum_ms / static_cast<double>(e.calls) : 0;
    m.max_ms = e.max_ms;
    auto percentile = [&](double q) {
      const auto need = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(e.calls)));
      std::uint64_t seen = 0;
      for (std::size_t b = 0; b < e.buckets.size(); ++b) {
        seen += e.buckets[b];
        if (seen >= need && seen > 0) return std::min(UpperBound(b), e.max_ms);
      }
      return e.max_ms;
    };
    m.p50_ms = percentile(0.50);
    m.p90_ms = percentile(0.90);
    m.p99_ms = percentile(0.99);
    out.push_back(std::move(m));
  }
  return out;
}

double RpcStats::uptime_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

}  // namespace orthonet
