// Time per stage of describing one object, on a real ModelNet10 cloud and the real MobileNet-v2:
// PCD decode, validation + reference frame, projection + rendering, CNN forward of the 3 views,
// pooling, GOOD, and exact nearest-view search over memories of 1k to 1M views (float32 and
// float16, one or two scan threads).
// Run: build/tools/bench/orthonet_stage_benchmark [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <fstream>
#include <iterator>
#include <map>
#include <random>

#include "orthonet/core/encoders/batching_encoder.h"
#include "orthonet/core/encoders/cnn_encoder.h"
#include "orthonet/core/encoders/good_descriptor.h"
#include "orthonet/core/encoders/projection.h"
#include "orthonet/core/geometry/object_cleanup.h"
#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/geometry/prepared_object.h"
#include "orthonet/core/memory/instance_memory.h"

namespace orthonet {
namespace {

std::string Shared(const std::string& rel) {
  const char* env = std::getenv("ORTHONET_SHARED_DIR");
  return std::string(env ? env : ORTHONET_SHARED_DIR) + "/" + rel;
}

std::string FileBytes(const std::string& rel) {
  std::ifstream in(Shared(rel), std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

const std::string& PcdBytes() {
  static const std::string bytes = FileBytes("datasets/modelnet10/chair/test/chair_0890.pcd");
  return bytes;
}

const PreparedObject& Chair() {
  static const PreparedObject object = *PrepareObject(*DecodePcd(PcdBytes()), ValidationLimits{});
  return object;
}

const CnnEncoder& Cnn(int resolution) {
  static std::map<int, std::unique_ptr<CnnEncoder>> encoders;
  auto& e = encoders[resolution];
  if (!e) {
    CnnOptions o;
    o.model_path = Shared("models/mobilenetv2-12-int8-dequant-f32.onnx");
    o.render.resolution = resolution;
    e = std::move(CnnEncoder::Load(o)).value();
  }
  return *e;
}

void BM_DecodePcd(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(DecodePcd(PcdBytes()));
}
BENCHMARK(BM_DecodePcd);

// A whole Kinect frame as RecognizeScene gets it: mOSD's learn33 (640 x 480, x y z rgba, binary
// compressed, the frame with the most objects).
void BM_DecodeScenePcd(benchmark::State& state) {
  static const std::string bytes = FileBytes("datasets/mosd/learn/learn33.pcd");
  for (auto _ : state) benchmark::DoNotOptimize(DecodePcd(bytes));
}
BENCHMARK(BM_DecodeScenePcd)->Unit(benchmark::kMillisecond);

void BM_ValidateAndFrame(benchmark::State& state) {
  const PointCloud cloud = *DecodePcd(PcdBytes());
  for (auto _ : state) benchmark::DoNotOptimize(PrepareObject(cloud, ValidationLimits{}));
}
BENCHMARK(BM_ValidateAndFrame);

// The cleanup before the frame (SensorCleanupDefaults: downsampling above 4,096 points, Euclidean
// clusters; with the argument 1, also smoothing within 2 spacings) of a ModelNet10 chair
// (1,024 points, nothing to remove) and of a dense crop: n points on the faces of a
// 30 x 20 x 10 cm box with 3% stray points beside it (a RealSense crop has 300,000 and more).
CleanupOptions Cleanup(std::int64_t smoothing) {
  CleanupOptions o = SensorCleanupDefaults();
  if (smoothing == 1) o.smoothing_radius = 2;
  return o;
}

PointCloud DenseCrop(std::size_t n) {
  PointCloud c;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0, 1);
  const float side[3] = {0.3f, 0.2f, 0.1f};
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector3f p(0.3f * u(rng), 0.2f * u(rng), 0.1f * u(rng));
    p[i % 3] = (i / 3) % 2 ? side[i % 3] : 0.0f;
    c.points.push_back(p);
  }
  for (std::size_t i = 0; i < n * 3 / 100; ++i) {
    c.points.emplace_back(0.6f + 0.3f * u(rng), 0.2f * u(rng), 0.1f * u(rng));
  }
  return c;
}

void BM_CleanupChair(benchmark::State& state) {
  const PointCloud cloud = *DecodePcd(PcdBytes());
  const CleanupOptions o = Cleanup(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(CleanObjectCloud(cloud, o, 16));
}
BENCHMARK(BM_CleanupChair)->ArgName("smoothing")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_CleanupDenseCrop(benchmark::State& state) {
  const PointCloud cloud = DenseCrop(static_cast<std::size_t>(state.range(0)));
  const CleanupOptions o = Cleanup(state.range(1));
  for (auto _ : state) benchmark::DoNotOptimize(CleanObjectCloud(cloud, o, 16));
}
BENCHMARK(BM_CleanupDenseCrop)
    ->ArgNames({"points", "smoothing"})
    ->ArgsProduct({{20000, 300000}, {0, 1}})
    ->Unit(benchmark::kMillisecond);

void BM_ProjectAndRender(benchmark::State& state) {
  RenderOptions o;
  o.resolution = static_cast<int>(state.range(0));
  for (auto _ : state) {
    benchmark::DoNotOptimize(RenderViews(ProjectOrthographic(Chair().local, Chair().frame), o));
  }
}
BENCHMARK(BM_ProjectAndRender)->Arg(150)->Arg(224);

// The same with the daemon's default image (point density, cnn_image = density).
void BM_ProjectAndRenderDensity(benchmark::State& state) {
  RenderOptions o;
  o.kind = ImageKind::kDensity;
  o.resolution = static_cast<int>(state.range(0));
  for (auto _ : state) {
    benchmark::DoNotOptimize(RenderViews(ProjectOrthographic(Chair().local, Chair().frame), o));
  }
}
BENCHMARK(BM_ProjectAndRenderDensity)->Arg(150);

// The physical floor of a Recognize: the raw CNN forward of the 3 views (batch of 3).
void BM_CnnForward3Views(benchmark::State& state) {
  const CnnEncoder& cnn = Cnn(static_cast<int>(state.range(0)));
  const auto views = cnn.Render(Chair());
  const std::vector<cv::Mat> batch(views.begin(), views.end());
  for (auto _ : state) benchmark::DoNotOptimize(cnn.Forward(batch, "feature"));
}
BENCHMARK(BM_CnnForward3Views)->Arg(112)->Arg(150)->Arg(224)->Unit(benchmark::kMillisecond);

// The whole encoder: projection, rendering, CNN, pooling.
void BM_CnnEncodeObject(benchmark::State& state) {
  const CnnEncoder& cnn = Cnn(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(cnn.Encode(Chair()));
}
BENCHMARK(BM_CnnEncodeObject)->Arg(150)->Unit(benchmark::kMillisecond);

// CNN forward of a batch of N images (N/3 objects); each size keeps its own network.
void BM_CnnForwardBatch(benchmark::State& state) {
  const CnnEncoder& cnn = Cnn(150);
  const auto views = cnn.Render(Chair());
  std::vector<cv::Mat> batch;
  for (int i = 0; i < state.range(0); ++i) batch.push_back(views[i % 3]);
  for (auto _ : state) benchmark::DoNotOptimize(cnn.Forward(batch, "feature"));
  state.counters["images/s"] = benchmark::Counter(static_cast<double>(state.range(0)),
                                                  benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_CnnForwardBatch)
    ->Arg(1)
    ->Arg(3)
    ->Arg(6)
    ->Arg(12)
    ->Arg(24)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// One caller through the daemon's cross-request queue: what batching costs when there is
// nobody to batch with (compare BM_CnnEncodeObject/150).
void BM_BatchingEncoderOneCaller(benchmark::State& state) {
  static const BatchingEncoder batching(Cnn(150), BatchingOptions{});
  for (auto _ : state) benchmark::DoNotOptimize(batching.Encode(Chair()));
}
BENCHMARK(BM_BatchingEncoderOneCaller)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MaxPool(benchmark::State& state) {
  std::vector<float> views(3 * 1280, 1.0f);
  for (auto _ : state) benchmark::DoNotOptimize(Pool(Pooling::kMax, views, 1280));
}
BENCHMARK(BM_MaxPool);

void BM_Good(benchmark::State& state) {
  GoodEncoder good{GoodOptions{}};
  for (auto _ : state) benchmark::DoNotOptimize(good.Encode(Chair()));
}
BENCHMARK(BM_Good);

// A memory of `views` descriptors of 1280 values (MobileNet-v2's feature), about half of them zero
// like the pooled ReLU features. Built once per size and precision (1M float32 views are 5 GB).
InstanceMemory& Memory(std::size_t views, DescriptorPrecision precision) {
  static std::map<std::pair<std::size_t, DescriptorPrecision>, std::unique_ptr<InstanceMemory>>
      memories;
  auto& m = memories[{views, precision}];
  if (!m) {
    constexpr std::size_t kDim = 1280;
    m = std::make_unique<InstanceMemory>(kDim, DistanceKind::kChiSquared,
                                         SearchOptions{precision, 1});
    std::uint64_t x = 88172645463325252ull;  // xorshift: filling 1.28e9 values must be quick
    m->Reserve(views);  // as orthonetd's start-up does (huge pages for the matrix)
    std::vector<float> d(kDim);
    for (std::size_t v = 0; v < views; ++v) {
      for (float& f : d) {
        x ^= x << 13, x ^= x >> 7, x ^= x << 17;
        f = (x & 1) ? static_cast<float>((x >> 40) & 0xffff) / 10000.0f : 0.0f;
      }
      m->Add(v + 1, "c" + std::to_string(v % 10), d);
    }
  }
  return *m;
}

// Exact chi-squared nearest-view classification: args views, precision (0 = float32,
// 1 = float16), scan threads.
void BM_NearestViewChi2(benchmark::State& state) {
  const auto views = static_cast<std::size_t>(state.range(0));
  const DescriptorPrecision precision =
      state.range(1) ? DescriptorPrecision::kFloat16 : DescriptorPrecision::kFloat32;
  InstanceMemory& base = Memory(views, precision);
  base.set_search_threads(static_cast<std::size_t>(state.range(2)));
  std::vector<float> q(base.dimension());
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(0, 6);
  for (float& f : q) f = u(rng);
  for (auto _ : state) benchmark::DoNotOptimize(base.Classify(q, 3, 0));
  state.counters["views"] = static_cast<double>(views);
  state.counters["bytes_per_view"] = static_cast<double>(base.descriptor_bytes_per_view());
  state.counters["GB/s"] = benchmark::Counter(
      static_cast<double>(views * base.descriptor_bytes_per_view()),
      benchmark::Counter::kIsIterationInvariantRate, benchmark::Counter::kIs1000);
}
BENCHMARK(BM_NearestViewChi2)
    ->ArgNames({"views", "f16", "threads"})
    ->ArgsProduct({{1000, 10000, 100000, 1000000}, {0, 1}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace orthonet

BENCHMARK_MAIN();
