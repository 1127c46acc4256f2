// orthonet-bench: drives a live orthonetd over gRPC with real ModelNet10 clouds from 1..N
// concurrent clients (each its own channel), Recognize-only or mixed with Teach, and prints
// p50/p95/p99 latency and throughput. In the same run and process it measures the raw CNN forward
// of 3 views (batch 3) and the best batched CNN throughput, and prints each figure's ratio to them.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <iomanip>
#include <iostream>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "eval_flags.h"
#include "manifest.h"
#include "orthonet/client/client.h"
#include "orthonet/core/encoders/cnn_encoder.h"
#include "orthonet/core/geometry/pcd_decoder.h"

namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

constexpr const char* kUsage = R"(usage: orthonet-bench --target HOST:PORT [options]

Load generator for orthonetd. Per client count it runs that many threads, each with its own
channel, sending Recognize (and, with --teach-fraction, Teach of one view) for --seconds, and
prints requests/s and latency percentiles. If the daemon's memory is empty it first teaches
--memory-per-class train objects per category. With --cnn-model it also measures, in this process,
the raw CNN forward of 3 views (batch 3, what one Recognize needs) and the batched CNN throughput
(--cnn-batch objects per forward) right before and right after each client count, and prints
the ratios. Against a daemon with a CNN queue it also prints, from GetStats around each row, the
objects per batch, the share of the row's time the network ran, and that time per object.

options:
  --target HOST:PORT     the daemon (start it with --encoder cnn to measure the CNN path)
  --manifest FILE        dataset (default ../shared/datasets/modelnet10/manifest.csv)
  --clients LIST         concurrent clients (default 1,2,4,8)
  --seconds S            per client count (default 10)
  --teach-fraction F     share of requests that are Teach (default 0)
  --memory-per-class N   taught first if the memory is empty (default 10)
  --cnn-model FILE       ONNX model for the in-process CNN reference (default: none); the
                         other --cnn-* keys of orthonetd set it up as the daemon is
                         (--cnn-input PX, --cnn-image KIND, ...: orthonet-eval offline --help
                         lists them; --model and --resolution are the older names);
                         its --cnn-engine is the daemon's unless given
  --cnn-batch N          objects per batched forward for the throughput reference (default 8)
  --token TOKEN          bearer token (daemon with tokens_file)
)";

struct Sample {
  double ms;
  bool ok;
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::min<double>(v.size() - 1, q * (v.size() - 1) + 0.5));
  return v[i];
}

std::vector<std::size_t> ParseList(const std::string& flag, const std::string& s) {
  std::vector<std::size_t> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(orthonet::FlagNumber<std::size_t>(flag, item));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace orthonet;
  std::string target, manifest_path = "../shared/datasets/modelnet10/manifest.csv", token;
  // The reference CNN, as orthonetd's cnn_* keys would set it up (no model: no reference).
  EncoderSettings reference_cnn;
  reference_cnn.kind = "cnn";
  std::vector<std::size_t> clients = {1, 2, 4, 8};
  double seconds = 10, teach_fraction = 0;
  std::size_t memory_per_class = 10, cnn_batch = 8;
  bool engine_given = false;  // --cnn-engine, else the reference runs the daemon's engine
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      if (a == "--target")
        target = value();
      else if (a == "--manifest")
        manifest_path = value();
      else if (a == "--clients")
        clients = ParseList(a, value());
      else if (a == "--seconds")
        seconds = FlagNumber<double>(a, value());
      else if (a == "--teach-fraction")
        teach_fraction = FlagNumber<double>(a, value());
      else if (a == "--memory-per-class")
        memory_per_class = FlagNumber<std::size_t>(a, value());
      else if (ParseEncoderFlag(a, value, reference_cnn)) {
        engine_given = engine_given || a == "--cnn-engine";
      } else if (a == "--cnn-batch")
        cnn_batch = FlagNumber<std::size_t>(a, value());
      else if (a == "--token")
        token = value();
      else if (a == "--help" || a == "-h") {
        std::cout << kUsage;
        return 0;
      } else {
        throw std::invalid_argument("unknown option " + a);
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "orthonet-bench: " << e.what() << "\n\n" << kUsage;
    return 2;
  }
  if (target.empty() || clients.empty() || cnn_batch == 0) {
    std::cerr << "orthonet-bench: --target is required\n\n" << kUsage;
    return 2;
  }
  auto manifest = ReadManifest(manifest_path);
  if (!manifest.ok()) {
    std::cerr << "orthonet-bench: " << manifest.status().message() << "\n";
    return 1;
  }
  // Queries: test objects; memory: train objects.
  std::vector<v1::PointCloud> queries;
  for (const ManifestEntry& e : SelectEntries(*manifest, "test", 20)) {
    v1::PointCloud c;
    std::string error;
    if (CloudFromPcdFile(e.path, &c, &error)) queries.push_back(std::move(c));
  }
  ClientOptions options{.timeout = std::chrono::seconds(60), .client_name = "orthonet-bench"};
  options.token = token;
  Client setup(target, options);
  auto info = setup.GetMemoryInfo();
  if (!info.ok()) {
    std::cerr << "orthonet-bench: " << target << ": " << info.status.error_message() << "\n";
    return 1;
  }
  if (info.response.views() == 0) {
    std::cerr << "teaching " << memory_per_class << " train objects per category first\n";
    for (const ManifestEntry& e : SelectEntries(*manifest, "train", memory_per_class)) {
      v1::PointCloud c;
      std::string error;
      if (!CloudFromPcdFile(e.path, &c, &error)) continue;
      auto r = setup.Teach(e.category, {c});
      if (!r.ok()) {
        std::cerr << "orthonet-bench: Teach: " << r.status.error_message() << "\n";
        return 1;
      }
    }
    info = setup.GetMemoryInfo();
  }
  std::cout << "daemon " << target << ": encoder " << info.response.encoder_fingerprint() << ", "
            << info.response.views() << " views; " << queries.size() << " query clouds; "
            << std::thread::hardware_concurrency() << " hardware threads here\n";
  if (!info.response.cnn_engine().empty()) {
    std::cout << "daemon's cnn_engine: " << info.response.cnn_engine() << "\n";
    // The reference runs what the daemon runs, unless --cnn-engine chose.
    if (!engine_given) {
      if (StatusOr<CnnEngine> e = ParseCnnEngine(info.response.cnn_engine()); e.ok()) {
        reference_cnn.cnn.engine = *e;
      }
    }
  }

  // In-process CNN reference, measured right before and right after each client count's load
  // (the daemon is idle then), so that each row's ratios compare numbers taken within seconds of
  // the load on this shared, noisy machine, and a slowdown during the row shows on both sides.
  std::unique_ptr<CnnEncoder> cnn;
  std::vector<cv::Mat> three, many;
  if (!reference_cnn.cnn.model_path.empty()) {
    auto encoder = CnnEncoder::Load(reference_cnn.cnn);
    if (!encoder.ok()) {
      std::cerr << "orthonet-bench: " << encoder.status().message() << "\n";
      return 1;
    }
    cnn = std::move(encoder).value();
    std::cout << "reference's cnn_engine: " << CnnEngineName(cnn->engine()) << "\n";
    auto cloud = LoadPcdFile(SelectEntries(*manifest, "test", 1).front().path);
    auto object = PrepareObject(std::move(cloud).value(), ValidationLimits{});
    const std::array<cv::Mat, 3> views = cnn->Render(*object);
    three.assign(views.begin(), views.end());
    for (std::size_t k = 0; k < cnn_batch; ++k) many.insert(many.end(), views.begin(), views.end());
  }
  // Adds ms of 15 3-view forwards to t3 and of 5 batched forwards to tb.
  auto reference = [&](std::vector<double>& t3, std::vector<double>& tb) {
    for (int k = 0; k < 15; ++k) {
      const auto t0 = Clock::now();
      (void)cnn->Forward(three, cnn->options().feature_output);
      t3.push_back(Ms(Clock::now() - t0));
    }
    for (int k = 0; k < 5; ++k) {
      const auto t0 = Clock::now();
      (void)cnn->Forward(many, cnn->options().feature_output);
      tb.push_back(Ms(Clock::now() - t0));
    }
  };
  if (cnn) {
    std::vector<double> t3, tb;
    reference(t3, tb);  // warm-up: both batch sizes allocate their networks
    std::cout << "raw CNN reference per row, in this process: the 3-view forward at "
              << reference_cnn.cnn.render.resolution << " px (median of 30) and a batch of "
              << cnn_batch
              << " objects (median of 10), measured half just before and half just after the "
                 "row's load\n";
  }

  // The daemon's CNN queue counters (GetStats), read around each row: how many objects each
  // batch took, how busy the network was, and what an object cost inside the daemon.
  auto queue_stats = [&]() -> std::optional<v1::EncoderQueueStats> {
    auto r = setup.GetStats();
    if (!r.ok() || !r.response.has_encoder_queue()) return std::nullopt;
    return r.response.encoder_queue();
  };
  const bool daemon_queue = queue_stats().has_value();
  std::cout << std::fixed
            << "\nclients  mix            requests   req/s     p50 ms   p95 ms   p99 ms  errors"
            << (cnn ? "   CNN3 ms  batch obj/s  p50/CNN3  thrpt/batchedCNN" : "")
            << (daemon_queue ? "  obj/batch      busy  daemon ms/obj  p50/net" : "") << "\n";
  for (std::size_t n : clients) {
    std::vector<double> t3, tb;
    if (cnn) reference(t3, tb);
    const std::optional<v1::EncoderQueueStats> q0 = queue_stats();
    std::vector<std::vector<Sample>> samples(n);
    std::atomic<std::size_t> taught{0};
    const auto deadline = Clock::now() + std::chrono::duration<double>(seconds);
    std::vector<std::thread> threads;
    const auto start = Clock::now();
    for (std::size_t t = 0; t < n; ++t) {
      threads.emplace_back([&, t] {
        Client c(target, options);
        std::mt19937 rng(static_cast<unsigned>(t + 1));
        std::uniform_real_distribution<double> coin(0, 1);
        for (std::size_t k = t; Clock::now() < deadline; k += n) {
          const v1::PointCloud& cloud = queries[k % queries.size()];
          const auto t0 = Clock::now();
          bool ok;
          if (coin(rng) < teach_fraction) {
            ok = c.Teach("bench-taught", {cloud}).ok();
            ++taught;
          } else {
            ok = c.Recognize(cloud).ok();
          }
          samples[t].push_back({Ms(Clock::now() - t0), ok});
        }
      });
    }
    for (auto& th : threads) th.join();
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    const std::optional<v1::EncoderQueueStats> q1 = queue_stats();
    std::vector<double> ms;
    std::size_t errors = 0;
    for (const auto& s : samples) {
      for (const Sample& x : s) {
        ms.push_back(x.ms);
        errors += !x.ok;
      }
    }
    if (cnn) reference(t3, tb);
    const double cnn3_ms = cnn ? Percentile(t3, 0.5) : 0;
    const double batched_objects_per_s =
        cnn ? 1000.0 * static_cast<double>(cnn_batch) / Percentile(tb, 0.5) : 0;
    const double rps = static_cast<double>(ms.size()) / elapsed;
    const double p50 = Percentile(ms, 0.5);
    std::ostringstream mix;
    mix << (teach_fraction > 0
                ? "mixed " + std::to_string(static_cast<int>(teach_fraction * 100)) + "% teach"
                : "recognize");
    std::cout << std::setw(7) << n << "  " << std::left << std::setw(15) << mix.str() << std::right
              << std::setw(8) << ms.size() << std::setw(8) << std::setprecision(1) << rps
              << std::setw(11) << std::setprecision(2) << p50 << std::setw(9)
              << Percentile(ms, 0.95) << std::setw(9) << Percentile(ms, 0.99) << std::setw(8)
              << errors;
    if (cnn) {
      std::cout << std::setw(10) << cnn3_ms << std::setw(13) << std::setprecision(1)
                << batched_objects_per_s << std::setw(10) << std::setprecision(2) << p50 / cnn3_ms
                << std::setw(12) << rps / batched_objects_per_s;
    }
    if (q0 && q1 && q1->objects() > q0->objects()) {
      const double objects = static_cast<double>(q1->objects() - q0->objects());
      const double busy_ms =
          static_cast<double>(q1->busy_microseconds() - q0->busy_microseconds()) / 1e3;
      const double batches = static_cast<double>(q1->batches() - q0->batches());
      std::cout << std::setw(9) << std::setprecision(2) << objects / batches << std::setw(10)
                << busy_ms / (1e3 * elapsed) << std::setw(15) << busy_ms / objects << std::setw(9)
                << p50 / (busy_ms / batches);
    }
    std::cout << "\n";
  }
  if (daemon_queue) {
    std::cout
        << "\nthe daemon's CNN queue during each row (GetStats): obj/batch = objects per batch it "
           "took, busy = share of the row's time the network was running, daemon ms/obj = "
           "that time per object, p50/net = the p50 latency over the network's time per batch "
           "(with 1 client: a Recognize over its own forward, measured in the same requests)\n";
  }
  // Leave the daemon as found, as far as this tool changed it.
  if (teach_fraction > 0) (void)setup.ForgetCategory("bench-taught");
  return 0;
}
