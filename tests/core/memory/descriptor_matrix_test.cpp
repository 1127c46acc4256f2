// The nearest-view scan's parts: half-float conversion (against the CPU's own F16C where it has
// it), the vector chi-squared kernels against the portable ones, the float16 matrix, and a scan
// split over threads giving exactly the single-thread answer.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "memory/distance_kernels.h"
#include "memory/half_float.h"
#include "orthonet/core/memory/descriptor_matrix.h"
#include "orthonet/core/memory/instance_memory.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace orthonet {
namespace {

std::uint16_t Bits(float x) { return FloatToHalf(x); }

TEST(HalfFloat, KnownEncodingsAndRounding) {
  EXPECT_EQ(Bits(0.0f), 0x0000);
  EXPECT_EQ(Bits(-0.0f), 0x8000);
  EXPECT_EQ(Bits(1.0f), 0x3c00);
  EXPECT_EQ(Bits(-2.0f), 0xc000);
  EXPECT_EQ(Bits(65504.0f), 0x7bff);               // largest half
  EXPECT_EQ(Bits(65519.0f), 0x7bff);               // below the halfway point to 65536
  EXPECT_EQ(Bits(65520.0f), 0x7c00);               // ties to even: infinity
  EXPECT_EQ(Bits(std::ldexp(1.0f, -14)), 0x0400);  // smallest normal
  EXPECT_EQ(Bits(std::ldexp(1.0f, -24)), 0x0001);  // smallest subnormal
  EXPECT_EQ(Bits(std::ldexp(1.0f, -25)), 0x0000);  // halfway to it: ties to even (0)
  EXPECT_EQ(Bits(std::ldexp(1.5f, -25)), 0x0001);
  EXPECT_EQ(Bits(1.0f + std::ldexp(1.0f, -11)), 0x3c00);      // halfway, even stays
  EXPECT_EQ(Bits(1.0f + 3 * std::ldexp(1.0f, -11)), 0x3c02);  // halfway, odd rounds up
  EXPECT_EQ(Bits(std::numeric_limits<float>::infinity()), 0x7c00);
  EXPECT_EQ(Bits(1e30f), 0x7c00);
  EXPECT_TRUE(std::isnan(HalfToFloat(Bits(std::numeric_limits<float>::quiet_NaN()))));
}

TEST(HalfFloat, EveryHalfSurvivesARoundTrip) {
  for (std::uint32_t h = 0; h <= 0xffff; ++h) {
    const float f = HalfToFloat(static_cast<std::uint16_t>(h));
    if (std::isnan(f)) continue;
    ASSERT_EQ(FloatToHalf(f), h) << std::hex << h;
  }
}

#if defined(__x86_64__)
__attribute__((target("f16c"))) std::uint16_t HardwareHalf(float x) {
  return static_cast<std::uint16_t>(_cvtss_sh(x, _MM_FROUND_TO_NEAREST_INT));
}

TEST(HalfFloat, MatchesTheCpusConversion) {
  if (!kernels::VectorKernelsActive()) GTEST_SKIP() << "no AVX2/FMA/F16C on this CPU";
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::uint32_t> any;
  for (int i = 0; i < 2'000'000; ++i) {
    // Every float bit pattern class: normals, subnormals, huge, tiny, both signs.
    std::uint32_t bits = any(rng);
    float x;
    std::memcpy(&x, &bits, sizeof x);
    if (std::isnan(x)) continue;
    ASSERT_EQ(FloatToHalf(x), HardwareHalf(x)) << std::hex << bits;
  }
  for (float x = 0; x < 70000; x += 0.37f) ASSERT_EQ(FloatToHalf(x), HardwareHalf(x)) << x;
}

TEST(HalfFloat, BulkConversionEqualsTheScalarOne) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> u(-70000, 70000);
  std::vector<float> src(1283);  // not a multiple of 8: the tail too
  for (float& x : src) x = u(rng) * (rng() % 3 == 0 ? 1e-6f : 1.0f);
  std::vector<std::uint16_t> dst(src.size());
  kernels::FloatsToHalves(src.data(), src.size(), dst.data());
  for (std::size_t i = 0; i < src.size(); ++i) ASSERT_EQ(dst[i], FloatToHalf(src[i])) << src[i];
}
#endif

std::vector<float> Random(std::mt19937& rng, std::size_t n, float zero_fraction) {
  std::uniform_real_distribution<float> u(0, 6);
  std::uniform_real_distribution<float> coin(0, 1);
  std::vector<float> v(n);
  for (float& x : v) x = coin(rng) < zero_fraction ? 0.0f : u(rng);
  return v;
}

TEST(DistanceKernels, VectorKernelsEqualThePortableOnes) {
  if (!kernels::VectorKernelsActive()) GTEST_SKIP() << "no AVX2/FMA/F16C: the portable kernels run";
  std::mt19937 rng(3);
  for (std::size_t n : {0u, 1u, 7u, 8u, 15u, 16u, 17u, 33u, 1280u, 3840u}) {
    const std::vector<float> p = Random(rng, n, 0.4f), q = Random(rng, n, 0.4f);
    std::vector<std::uint16_t> qh(n);
    for (std::size_t i = 0; i < n; ++i) qh[i] = FloatToHalf(q[i]);
    const float reference = kernels::ChiSquaredF32Portable(p.data(), q.data(), n);
    EXPECT_NEAR(kernels::ChiSquaredF32(p.data(), q.data(), n), reference, 1e-5 * (1 + reference))
        << n;
    const float half_reference = kernels::ChiSquaredF16Portable(p.data(), qh.data(), n);
    EXPECT_NEAR(kernels::ChiSquaredF16(p.data(), qh.data(), n), half_reference,
                1e-5 * (1 + half_reference))
        << n;
  }
}

TEST(DistanceKernels, HalfStorageMovesTheDistanceByWellUnderAPercent) {
  std::mt19937 rng(4);
  for (std::size_t n : {1u, 17u, 1280u, 3840u}) {
    const std::vector<float> p = Random(rng, n, 0.4f), q = Random(rng, n, 0.4f);
    std::vector<std::uint16_t> qh(n);
    for (std::size_t i = 0; i < n; ++i) qh[i] = FloatToHalf(q[i]);
    const float exact = kernels::ChiSquaredF32(p.data(), q.data(), n);
    EXPECT_NEAR(kernels::ChiSquaredF16(p.data(), qh.data(), n), exact, 2e-3 * (1 + exact)) << n;
  }
}

TEST(DistanceKernels, EmptyBinsAndNaNContributeNothing) {
  std::vector<float> p(40, 0.0f), q(40, 0.0f);
  EXPECT_EQ(kernels::ChiSquaredF32(p.data(), q.data(), p.size()), 0.0f);
  p[3] = 2;                                         // (2-0)^2/2 = 2
  q[20] = 4;                                        // (0-4)^2/4 = 4
  q[10] = std::numeric_limits<float>::quiet_NaN();  // in the vector part (first 32 values)
  q[39] = std::numeric_limits<float>::quiet_NaN();  // in the scalar tail
  EXPECT_FLOAT_EQ(kernels::ChiSquaredF32(p.data(), q.data(), p.size()), 3.0f);
  EXPECT_FLOAT_EQ(kernels::ChiSquaredF32Portable(p.data(), q.data(), p.size()), 3.0f);
}

TEST(DescriptorMatrix, Float16RowsAreTheRoundedDescriptors) {
  DescriptorMatrix m(4, DescriptorPrecision::kFloat16);
  EXPECT_EQ(m.bytes_per_row(), 8u);
  m.Append(std::vector<float>{1.0f, 0.1f, 1000.25f, 0.0f});
  m.Append(std::vector<float>{2.0f, 3.0f, 4.0f, 5.0f});
  ASSERT_EQ(m.rows(), 2u);
  const std::vector<float> r0 = m.Row(0);
  EXPECT_EQ(r0[0], 1.0f);
  EXPECT_NEAR(r0[1], 0.1f, 1e-4);
  EXPECT_EQ(r0[2], 1000.0f);  // 11 significant bits: the .25 is gone
  m.CopyRow(1, 0);
  m.PopBack();
  EXPECT_EQ(m.rows(), 1u);
  EXPECT_EQ(m.Row(0), (std::vector<float>{2, 3, 4, 5}));
  EXPECT_THROW(m.Append(std::vector<float>{1, 2}), std::invalid_argument);
  EXPECT_EQ(DescriptorMatrix(1280, DescriptorPrecision::kFloat32).bytes_per_row(), 5120u);
}

TEST(DescriptorMatrix, EveryDistanceWorksOnHalfRows) {
  std::mt19937 rng(5);
  DescriptorMatrix f32(64, DescriptorPrecision::kFloat32), f16(64, DescriptorPrecision::kFloat16);
  for (int r = 0; r < 20; ++r) {
    const std::vector<float> v = Random(rng, 64, 0.3f);
    f32.Append(v);
    f16.Append(v);
  }
  const std::vector<float> q = Random(rng, 64, 0.3f);
  for (DistanceKind kind : {DistanceKind::kChiSquared, DistanceKind::kL2,
                            DistanceKind::kJensenShannon, DistanceKind::kCosine}) {
    std::vector<float> a(20), b(20);
    f32.Distances(kind, q, 0, 20, a.data());
    f16.Distances(kind, q, 0, 20, b.data());
    for (int r = 0; r < 20; ++r) EXPECT_NEAR(a[r], b[r], 2e-3 * (1 + a[r])) << DistanceName(kind);
  }
}

// Big enough that the scan is split: 2,000 views x 1,280 values > kParallelScanValues.
InstanceMemory Filled(SearchOptions options, std::mt19937 rng) {
  InstanceMemory m(1280, DistanceKind::kChiSquared, options);
  for (std::uint64_t v = 1; v <= 2000; ++v)
    m.Add(v, "c" + std::to_string(v % 17), Random(rng, 1280, 0.5f));
  return m;
}

TEST(InstanceMemoryScan, ThreadedScanGivesTheSingleThreadAnswer) {
  std::mt19937 rng(11);
  InstanceMemory one = Filled({DescriptorPrecision::kFloat32, 1}, rng);
  InstanceMemory three = Filled({DescriptorPrecision::kFloat32, 3}, rng);
  ASSERT_GT(one.num_views() * one.dimension(), InstanceMemory::kParallelScanValues);
  std::mt19937 queries(12);
  for (int i = 0; i < 5; ++i) {
    const std::vector<float> q = Random(queries, 1280, 0.5f);
    const std::vector<Neighbour> a = one.Nearest(q, 10), b = three.Nearest(q, 10);
    ASSERT_EQ(a.size(), 10u);
    for (std::size_t k = 0; k < a.size(); ++k) {
      EXPECT_EQ(a[k].view_id, b[k].view_id);
      EXPECT_EQ(a[k].distance, b[k].distance);  // the same kernel on the same rows: bit equal
    }
    const Classification ca = one.Classify(q, 5, 0, 3), cb = three.Classify(q, 5, 0, 3);
    EXPECT_EQ(ca.category, cb.category);
    EXPECT_EQ(ca.distance, cb.distance);
    ASSERT_EQ(ca.candidates.size(), cb.candidates.size());
    for (std::size_t k = 0; k < ca.candidates.size(); ++k) {
      EXPECT_EQ(ca.candidates[k].view_id, cb.candidates[k].view_id);
    }
  }
}

TEST(InstanceMemoryScan, Float16MemoryFindsTheSameNeighbours) {
  std::mt19937 rng(21);
  InstanceMemory f32 = Filled({DescriptorPrecision::kFloat32, 2}, rng);
  InstanceMemory f16 = Filled({DescriptorPrecision::kFloat16, 2}, rng);
  EXPECT_EQ(f16.descriptor_bytes_per_view() * 2, f32.descriptor_bytes_per_view());
  // A query near view 700: both precisions find it first, at nearly the same distance.
  std::mt19937 again(21);
  std::vector<float> target;
  for (int v = 1; v <= 700; ++v) target = Random(again, 1280, 0.5f);
  for (float& x : target) x *= 1.01f;
  const std::vector<Neighbour> a = f32.Nearest(target, 3), b = f16.Nearest(target, 3);
  EXPECT_EQ(a[0].view_id, 700u);
  EXPECT_EQ(b[0].view_id, 700u);
  EXPECT_NEAR(a[0].distance, b[0].distance, 2e-3 * (1 + a[0].distance));
  // Removal keeps the half matrix consistent: removing view 1 moves the last row (view 2000)
  // into its place, and view 2000 must still be found at its own descriptor.
  std::vector<float> last;
  for (int v = 701; v <= 2000; ++v) last = Random(again, 1280, 0.5f);
  ASSERT_TRUE(f16.RemoveView(1));
  const std::vector<Neighbour> moved = f16.Nearest(last, 1);
  EXPECT_EQ(moved[0].view_id, 2000u);
  EXPECT_LT(moved[0].distance, 1e-2);
  EXPECT_EQ(f16.Nearest(target, 1)[0].view_id, 700u);
  EXPECT_EQ(f16.RemoveCategory("c5"), f32.RemoveCategory("c5"));  // view 700 is in c3
  EXPECT_EQ(f16.Nearest(target, 1)[0].view_id, 700u);
  EXPECT_EQ(f16.Nearest(last, 1)[0].view_id, 2000u);  // 2000 % 17 = 11, not removed
}

TEST(InstanceMemoryScan, ZeroThreadsMeansOnePerHardwareThread) {
  InstanceMemory m(8, DistanceKind::kChiSquared, {DescriptorPrecision::kFloat32, 0});
  EXPECT_GE(m.search_options().threads, 1u);
}

}  // namespace
}  // namespace orthonet
