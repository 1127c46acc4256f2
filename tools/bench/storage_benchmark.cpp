// What the learned memory costs on disk and at start-up: a Teach's durable commit (one view, one
// transaction, synchronous=FULL), and loading 100k stored views into the RAM index the way
// orthonetd starts (MemoryStore::ForEachView -> InstanceMemory::Add), for float32 and float16 RAM.
// Counters give the bytes per view on disk (file size / views) and in RAM (descriptor matrix).
// The 100k-view file is built once per run in a temporary folder (about 1.7 GB: each view keeps
// its 1,024-point raw cloud for re-encoding) and removed at exit. Its pages are in the OS cache
// when loaded: a warm start, as after a daemon restart; a cold boot adds the disk's read time.
// ORTHONET_BENCH_100K_DB=FILE keeps that file and reuses it on later runs.
// Run: build/tools/bench/orthonet_storage_benchmark [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include "orthonet/core/memory/instance_memory.h"
#include "orthonet/storage/memory_store.h"

namespace orthonet {
namespace {

constexpr std::size_t kDim = 1280;  // MobileNet-v2's pooled feature
constexpr std::size_t kPoints = 1024;

class TempDir {
 public:
  TempDir() {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "orthonet-bench-XXXXXX").string();
    if (!mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

TempDir& Dir() {
  static TempDir dir;
  return dir;
}

// Resident memory of this process (Linux), for the RAM a loaded memory really takes.
double ResidentBytes() {
  std::ifstream statm("/proc/self/statm");
  double pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * static_cast<double>(sysconf(_SC_PAGESIZE));
}

NewView RandomView(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0, 6), c(-0.5f, 0.5f);
  NewView v;
  v.descriptor.resize(kDim);
  for (float& x : v.descriptor) x = rng() & 1 ? u(rng) : 0.0f;
  v.xyz.resize(3 * kPoints);
  for (float& x : v.xyz) x = c(rng);
  return v;
}

void BM_TeachCommitOneView(benchmark::State& state) {
  const std::string path = (Dir().path() / "commit.db").string();
  std::unique_ptr<MemoryStore> db = std::move(OpenMemoryStore(path)).value();
  std::mt19937 rng(1);
  const std::vector<NewView> views{RandomView(rng)};
  std::uint64_t n = 0;
  for (auto _ : state) {
    auto r = db->InsertViews("mug", ViewSource::kTeach, "bench", views, "bench",
                             "r" + std::to_string(n++));
    if (!r.ok()) state.SkipWithError(r.status().message().c_str());
  }
}
BENCHMARK(BM_TeachCommitOneView)->Unit(benchmark::kMillisecond)->UseRealTime();

// ORTHONET_BENCH_100K_DB=FILE keeps the 100k-view file there and reuses it on later runs.
const std::string& HundredThousandViews() {
  static const std::string path = [] {
    const char* keep = std::getenv("ORTHONET_BENCH_100K_DB");
    const std::string p = keep ? std::string(keep) : (Dir().path() / "100k.db").string();
    if (keep && std::filesystem::exists(p)) return p;
    std::unique_ptr<MemoryStore> db = std::move(OpenMemoryStore(p)).value();
    std::mt19937 rng(2);
    std::vector<NewView> batch;
    for (std::size_t v = 0; v < 100'000; v += batch.size()) {
      batch.clear();
      for (std::size_t i = 0; i < 64 && v + i < 100'000; ++i) batch.push_back(RandomView(rng));
      if (!db->InsertViews("c" + std::to_string(v % 50), ViewSource::kTeach, "bench", batch,
                           "bench", "")
               .ok()) {
        throw std::runtime_error("cannot build " + p);
      }
    }
    return p;
  }();
  return path;
}

// Start-up: open the file, read every view, build the RAM index. Arg: 0 = float32, 1 = float16.
void BM_StartupLoad100kViews(benchmark::State& state) {
  const std::string& path = HundredThousandViews();
  const DescriptorPrecision precision =
      state.range(0) ? DescriptorPrecision::kFloat16 : DescriptorPrecision::kFloat32;
  std::size_t views = 0, bytes_per_view = 0;
  double resident = 0;
  for (auto _ : state) {
    const double before = ResidentBytes();
    std::unique_ptr<MemoryStore> db = std::move(OpenMemoryStore(path)).value();
    InstanceMemory memory(kDim, DistanceKind::kChiSquared, {precision, 1});
    memory.Reserve(db->CountViews().value());  // as orthonetd's LearnedMemory does
    Status s = db->ForEachView([&](LoadedView&& v) { memory.Add(v.id, v.category, v.descriptor); });
    if (!s.ok()) state.SkipWithError(s.message().c_str());
    views = memory.num_views();
    bytes_per_view = memory.descriptor_bytes_per_view();
    db.reset();  // SQLite's page cache is not the memory's
    // The first iteration only: later ones reuse memory the allocator kept from the previous.
    if (resident == 0) resident = ResidentBytes() - before;
  }
  state.counters["views"] = static_cast<double>(views);
  state.counters["disk_bytes_per_view"] =
      static_cast<double>(std::filesystem::file_size(path)) / static_cast<double>(views);
  state.counters["ram_descriptor_bytes_per_view"] = static_cast<double>(bytes_per_view);
  // Everything the loaded memory holds (matrix, ids, category index, hash map), as resident set.
  state.counters["ram_bytes_per_view"] = resident / static_cast<double>(views);
}
// The SQLite part alone: every view read, nothing kept.
void BM_StartupReadOnly100kViews(benchmark::State& state) {
  const std::string& path = HundredThousandViews();
  for (auto _ : state) {
    std::unique_ptr<MemoryStore> db = std::move(OpenMemoryStore(path)).value();
    std::size_t n = 0;
    Status s = db->ForEachView([&](LoadedView&& v) { n += v.descriptor.size(); });
    if (!s.ok()) state.SkipWithError(s.message().c_str());
    benchmark::DoNotOptimize(n);
  }
}
BENCHMARK(BM_StartupReadOnly100kViews)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

BENCHMARK(BM_StartupLoad100kViews)
    ->ArgName("f16")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

}  // namespace
}  // namespace orthonet

BENCHMARK_MAIN();
