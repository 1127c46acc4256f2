#include "offline_evaluation.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <iostream>
#include <mutex>
#include <thread>

#include "orthonet/core/instance_memory.h"
#include "orthonet/core/pcd_decoder.h"
#include "orthonet/core/prepared_object.h"

namespace orthonet {
namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

struct Encoded {
  std::vector<float> descriptor;
  bool ok = false;
  double load_ms = 0, prepare_ms = 0, encode_ms = 0;
};

// Encodes entries in parallel; each slot is written by one thread only.
std::vector<Encoded> EncodeAll(const std::vector<ManifestEntry>& entries, const Encoder& encoder,
                               const OfflineOptions& options, const char* what) {
  std::vector<Encoded> out(entries.size());
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex print;
  auto work = [&] {
    for (std::size_t i; (i = next++) < entries.size();) {
      Encoded& e = out[i];
      const auto t0 = Clock::now();
      StatusOr<PointCloud> cloud = LoadPcdFile(entries[i].path);
      const auto t1 = Clock::now();
      e.load_ms = Ms(t1 - t0);
      if (!cloud.ok()) continue;
      StatusOr<PreparedObject> object = PrepareObject(std::move(cloud).value(), ValidationLimits{});
      const auto t2 = Clock::now();
      e.prepare_ms = Ms(t2 - t1);
      if (!object.ok()) continue;
      StatusOr<Descriptor> d = encoder.Encode(*object);
      e.encode_ms = Ms(Clock::now() - t2);
      if (!d.ok()) continue;
      e.descriptor = std::move(d).value();
      e.ok = true;
      const std::size_t n = ++done;
      if (options.progress && (n % 200 == 0 || n == entries.size())) {
        std::lock_guard lock(print);
        std::cerr << "\r" << what << ": " << n << "/" << entries.size() << std::flush;
        if (n == entries.size()) std::cerr << "\n";
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < std::max(1u, options.threads); ++t) pool.emplace_back(work);
  for (auto& t : pool) t.join();
  return out;
}

}  // namespace

StatusOr<OfflineResult> RunOffline(const std::vector<ManifestEntry>& manifest,
                                   const Encoder& encoder, const OfflineOptions& options) {
  const std::vector<ManifestEntry> train = SelectEntries(manifest, "train", options.limit_per_class);
  const std::vector<ManifestEntry> test = SelectEntries(manifest, "test", options.limit_per_class);
  if (train.empty() || test.empty()) return InvalidArgument("manifest has no train or no test rows");

  OfflineResult r;
  for (const auto& e : manifest) {
    if (std::find(r.categories.begin(), r.categories.end(), e.category) == r.categories.end()) {
      r.categories.push_back(e.category);
    }
  }
  std::sort(r.categories.begin(), r.categories.end());
  auto index_of = [&](const std::string& c) {
    return static_cast<std::size_t>(
        std::find(r.categories.begin(), r.categories.end(), c) - r.categories.begin());
  };

  const std::vector<Encoded> train_enc = EncodeAll(train, encoder, options, "train");
  InstanceMemory memory(encoder.dimension(), options.distance);
  for (std::size_t i = 0; i < train.size(); ++i) {
    if (!train_enc[i].ok) {
      ++r.skipped;
      continue;
    }
    memory.Add(i + 1, train[i].category, train_enc[i].descriptor);
    ++r.train;
  }
  const std::vector<Encoded> test_enc = EncodeAll(test, encoder, options, "test");

  const std::size_t k = r.categories.size();
  r.confusion.assign(k, std::vector<int>(k, 0));
  std::vector<int> per_total(k, 0), per_correct(k, 0);
  double search_ms = 0;
  std::vector<float> nn;
  for (std::size_t i = 0; i < test.size(); ++i) {
    if (!test_enc[i].ok) {
      ++r.skipped;
      continue;
    }
    const auto t0 = Clock::now();
    const Classification c = memory.Classify(test_enc[i].descriptor, 1, 0);
    search_ms += Ms(Clock::now() - t0);
    nn.push_back(c.distance);
    const std::size_t truth = index_of(test[i].category), predicted = index_of(c.category);
    ++r.test;
    ++per_total[truth];
    if (predicted < k) ++r.confusion[truth][predicted];
    if (truth == predicted) {
      ++r.correct;
      ++per_correct[truth];
    }
  }
  r.aia = r.test ? static_cast<double>(r.correct) / static_cast<double>(r.test) : 0;
  double sum = 0;
  int classes = 0;
  for (std::size_t c = 0; c < k; ++c) {
    if (per_total[c] == 0) continue;
    const double acc = static_cast<double>(per_correct[c]) / per_total[c];
    r.per_class[r.categories[c]] = acc;
    sum += acc;
    ++classes;
  }
  r.aca = classes ? sum / classes : 0;
  std::sort(nn.begin(), nn.end());
  auto pct = [&](double q) {
    return nn.empty() ? 0.0 : nn[std::min(nn.size() - 1, static_cast<std::size_t>(q * nn.size()))];
  };
  r.nn_p50 = pct(0.5);
  r.nn_p95 = pct(0.95);
  r.nn_p99 = pct(0.99);
  r.nn_max = nn.empty() ? 0 : nn.back();

  double load = 0, prepare = 0, encode = 0;
  std::size_t n = 0;
  for (const auto* set : {&train_enc, &test_enc}) {
    for (const Encoded& e : *set) {
      load += e.load_ms;
      prepare += e.prepare_ms;
      encode += e.encode_ms;
      ++n;
    }
  }
  r.times = {load / n, prepare / n, encode / n, r.test ? search_ms / r.test : 0};
  return r;
}

}  // namespace orthonet
