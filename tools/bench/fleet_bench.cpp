// orthonet-fleet-bench: what a fleet of daemons on one memory costs and how fast it converges,
// measured through the real client against running daemons (docs/results/fleet.md).
//   lag:        one Teach after another on the first target; after each, how long until every
//               other target serves its memory_version (polled GetMemoryInfo), or, every other
//               Teach, how long a Recognize with min_memory_version takes there.
//   throughput: K clients per target teach one view per call for S seconds.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "eval_flags.h"
#include "manifest.h"
#include "orthonet/client/client.h"

namespace orthonet {
namespace {

constexpr const char* kUsage =
    R"(usage: orthonet-fleet-bench lag|throughput --targets A,B,... [options]

  --targets LIST        host:port of each daemon (all on one memory; the first is taught in lag)
  --manifest FILE       dataset (default ../shared/datasets/modelnet10/manifest.csv)
  --teaches N           lag: how many teaches (default 1000)
  --clients K           throughput: clients per target (default 1)
  --seconds S           throughput: how long (default 10)
)";

using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

std::string Percentiles(std::vector<double> v) {
  if (v.empty()) return "none";
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
  };
  char out[160];
  std::snprintf(out, sizeof out, "p50 %.2f ms, p90 %.2f ms, p99 %.2f ms, max %.2f ms (n=%zu)",
                at(0.5), at(0.9), at(0.99), v.back(), v.size());
  return out;
}

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string part; std::getline(ss, part, ',');) out.push_back(part);
  return out;
}

int Lag(const std::vector<std::string>& targets, const std::vector<v1::PointCloud>& clouds,
        int teaches) {
  std::vector<std::unique_ptr<Client>> c;
  for (const auto& t : targets) c.push_back(std::make_unique<Client>(t));
  std::vector<double> polled, waited, plain;
  for (int i = 0; i < teaches; ++i) {
    const v1::PointCloud& cloud = clouds[static_cast<std::size_t>(i) % clouds.size()];
    auto taught = c[0]->Teach("lag-" + std::to_string(i % 10), {cloud});
    if (!taught.ok()) {
      std::cerr << "Teach: " << taught.status.error_message() << "\n";
      return 1;
    }
    const std::uint64_t v = taught.response.memory_version();
    const auto t0 = Clock::now();
    if (i % 2 == 0) {
      // Until every other daemon serves v: the replication lag itself.
      std::vector<std::thread> watchers;
      std::vector<double> seen(c.size(), 0);
      for (std::size_t d = 1; d < c.size(); ++d) {
        watchers.emplace_back([&, d] {
          for (;;) {
            auto info = c[d]->GetMemoryInfo();
            if (info.ok() && info.response.memory_version() >= v) break;
          }
          seen[d] = Ms(Clock::now() - t0);
        });
      }
      for (auto& w : watchers) w.join();
      polled.insert(polled.end(), seen.begin() + 1, seen.end());
    } else {
      // Read-your-writes: a Recognize that names the version, at once.
      std::vector<std::thread> readers;
      std::vector<double> took(c.size(), 0), alone(c.size(), 0);
      for (std::size_t d = 1; d < c.size(); ++d) {
        readers.emplace_back([&, d] {
          v1::RecognizeRequest req;
          *req.mutable_cloud() = cloud;
          req.set_min_memory_version(v);
          auto r = c[d]->Recognize(req);
          took[d] = Ms(Clock::now() - t0);
          if (!r.ok() || r.response.memory_version() < v) took[d] = -1;
          const auto t1 = Clock::now();  // the same Recognize once the version is there
          (void)c[d]->Recognize(cloud);
          alone[d] = Ms(Clock::now() - t1);
        });
      }
      for (auto& r : readers) r.join();
      for (std::size_t d = 1; d < c.size(); ++d) {
        if (took[d] < 0) {
          std::cerr << "a Recognize with min_memory_version failed\n";
          return 1;
        }
        waited.push_back(took[d]);
        plain.push_back(alone[d]);
      }
    }
  }
  std::cout << "replication lag, Teach returned on the first daemon until each other daemon "
               "serves its memory_version (GetMemoryInfo polled): "
            << Percentiles(polled) << "\n"
            << "Recognize with min_memory_version sent right after the Teach returned: "
            << Percentiles(waited) << "\n"
            << "the same Recognize without waiting for anything: " << Percentiles(plain) << "\n";
  return 0;
}

int Throughput(const std::vector<std::string>& targets, const std::vector<v1::PointCloud>& clouds,
               int clients, double seconds) {
  std::atomic<bool> stop{false};
  std::atomic<long> ok{0}, failed{0};
  std::vector<std::vector<double>> latency(targets.size() * static_cast<std::size_t>(clients));
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < targets.size(); ++t) {
    for (int k = 0; k < clients; ++k) {
      const std::size_t slot = t * static_cast<std::size_t>(clients) + static_cast<std::size_t>(k);
      threads.emplace_back([&, t, slot] {
        Client c(targets[t]);
        for (std::size_t i = 0; !stop; ++i) {
          const auto t0 = Clock::now();
          auto r = c.Teach(
              "load-" + std::to_string(slot % 10), {clouds[(slot + i) % clouds.size()]},
              "bench-" + std::to_string(slot) + "-" + std::to_string(i) + "-" +
                  std::to_string(std::chrono::system_clock::now().time_since_epoch().count()));
          (r.ok() ? ok : failed)++;
          latency[slot].push_back(Ms(Clock::now() - t0));
        }
      });
    }
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  stop = true;
  for (auto& t : threads) t.join();
  std::vector<double> all;
  for (auto& l : latency) all.insert(all.end(), l.begin(), l.end());
  std::printf("%zu daemons x %d clients: %.1f teaches/s (%ld ok, %ld failed in %.0f s); Teach %s\n",
              targets.size(), clients, static_cast<double>(ok) / seconds, ok.load(), failed.load(),
              seconds, Percentiles(all).c_str());
  return failed > 0 ? 1 : 0;
}

}  // namespace
}  // namespace orthonet

int main(int argc, char** argv) {
  using namespace orthonet;
  if (argc < 2 || std::string(argv[1]) == "--help") {
    std::cerr << kUsage;
    return argc < 2 ? 2 : 0;
  }
  const std::string mode = argv[1];
  std::vector<std::string> targets;
  std::string manifest_path = "../shared/datasets/modelnet10/manifest.csv";
  int teaches = 1000, clients = 1;
  double seconds = 10;
  try {
    for (int i = 2; i + 1 < argc; i += 2) {
      const std::string a = argv[i], v = argv[i + 1];
      if (a == "--targets") {
        targets = Split(v);
      } else if (a == "--manifest") {
        manifest_path = v;
      } else if (a == "--teaches") {
        teaches = FlagNumber<int>(a, v);
      } else if (a == "--clients") {
        clients = FlagNumber<int>(a, v);
      } else if (a == "--seconds") {
        seconds = FlagNumber<double>(a, v);
      } else {
        std::cerr << "unknown option " << a << "\n" << kUsage;
        return 2;
      }
    }
  } catch (const std::invalid_argument& e) {
    std::cerr << e.what() << "\n" << kUsage;
    return 2;
  }
  if (targets.empty() || (mode == "lag" && targets.size() < 2)) {
    std::cerr << "--targets: lag needs two or more, throughput one or more\n" << kUsage;
    return 2;
  }
  auto manifest = ReadManifest(manifest_path);
  if (!manifest.ok()) {
    std::cerr << manifest.status().message() << "\n";
    return 1;
  }
  std::vector<v1::PointCloud> clouds;
  for (const auto& e : *manifest) {
    if (e.split != "train" || clouds.size() >= 50) continue;
    v1::PointCloud c;
    std::string error;
    if (!CloudFromPcdFile(e.path, &c, &error)) {
      std::cerr << error << "\n";
      return 1;
    }
    clouds.push_back(std::move(c));
  }
  if (mode == "lag") return Lag(targets, clouds, teaches);
  if (mode == "throughput") return Throughput(targets, clouds, clients, seconds);
  std::cerr << "unknown mode " << mode << "\n" << kUsage;
  return 2;
}
