#include "memory/distance_kernels.h"

#include "memory/half_float.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define ORTHONET_X86_KERNELS 1
#include <cpuid.h>
#include <immintrin.h>
#endif

namespace orthonet::kernels {

float ChiSquaredF32Portable(const float* p, const float* q, std::size_t n) {
  float sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float s = p[i] + q[i];
    const float d = p[i] - q[i];
    sum += s > 0 ? d * d / s : 0.0f;
  }
  return 0.5f * sum;
}

float ChiSquaredF16Portable(const float* p, const std::uint16_t* q, std::size_t n) {
  float sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float b = HalfToFloat(q[i]);
    const float s = p[i] + b;
    const float d = p[i] - b;
    sum += s > 0 ? d * d / s : 0.0f;
  }
  return 0.5f * sum;
}

#ifdef ORTHONET_X86_KERNELS
namespace {

// One 8-lane step: (a-b)^2/(a+b), zero where a+b is not > 0 (0/0 and NaN lanes are masked out).
__attribute__((target("avx2,fma,f16c"))) inline __m256 Chi2Lanes(__m256 a, __m256 b) {
  const __m256 s = _mm256_add_ps(a, b);
  const __m256 d = _mm256_sub_ps(a, b);
  const __m256 positive = _mm256_cmp_ps(s, _mm256_setzero_ps(), _CMP_GT_OQ);
  return _mm256_and_ps(positive, _mm256_div_ps(_mm256_mul_ps(d, d), s));
}

__attribute__((target("avx2,fma,f16c"))) inline float Sum8(__m256 v) {
  const __m128 x = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  const __m128 y = _mm_add_ps(x, _mm_movehl_ps(x, x));
  return _mm_cvtss_f32(_mm_add_ss(y, _mm_shuffle_ps(y, y, 1)));
}

// Two accumulators so that consecutive divisions overlap.
__attribute__((target("avx2,fma,f16c"))) float ChiSquaredF32Avx2(const float* p, const float* q,
                                                                 std::size_t n) {
  __m256 acc0 = _mm256_setzero_ps(), acc1 = _mm256_setzero_ps();
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    acc0 = _mm256_add_ps(acc0, Chi2Lanes(_mm256_loadu_ps(p + i), _mm256_loadu_ps(q + i)));
    acc1 = _mm256_add_ps(acc1, Chi2Lanes(_mm256_loadu_ps(p + i + 8), _mm256_loadu_ps(q + i + 8)));
  }
  float sum = Sum8(_mm256_add_ps(acc0, acc1));
  for (; i < n; ++i) {
    const float s = p[i] + q[i], d = p[i] - q[i];
    sum += s > 0 ? d * d / s : 0.0f;
  }
  return 0.5f * sum;
}

__attribute__((target("avx2,fma,f16c"))) float ChiSquaredF16Avx2(const float* p,
                                                                 const std::uint16_t* q,
                                                                 std::size_t n) {
  __m256 acc0 = _mm256_setzero_ps(), acc1 = _mm256_setzero_ps();
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    const __m256 b0 = _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(q + i)));
    const __m256 b1 = _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(q + i + 8)));
    acc0 = _mm256_add_ps(acc0, Chi2Lanes(_mm256_loadu_ps(p + i), b0));
    acc1 = _mm256_add_ps(acc1, Chi2Lanes(_mm256_loadu_ps(p + i + 8), b1));
  }
  float sum = Sum8(_mm256_add_ps(acc0, acc1));
  for (; i < n; ++i) {
    const float b = HalfToFloat(q[i]);
    const float s = p[i] + b, d = p[i] - b;
    sum += s > 0 ? d * d / s : 0.0f;
  }
  return 0.5f * sum;
}

__attribute__((target("avx2,fma,f16c"))) void FloatsToHalvesF16c(const float* src, std::size_t n,
                                                                 std::uint16_t* dst) {
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m128i h = _mm256_cvtps_ph(_mm256_loadu_ps(src + i), _MM_FROUND_TO_NEAREST_INT);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(dst + i), h);
  }
  for (; i < n; ++i) dst[i] = FloatToHalf(src[i]);
}

// F16C from CPUID leaf 1 (ECX bit 29): clang's __builtin_cpu_supports does not know "f16c".
bool CpuHasF16c() {
  unsigned a = 0, b = 0, c = 0, d = 0;
  return __get_cpuid(1, &a, &b, &c, &d) != 0 && (c & (1u << 29)) != 0;
}

bool CpuHasAvx2() {
  static const bool has =
      __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && CpuHasF16c();
  return has;
}

}  // namespace

bool VectorKernelsActive() { return CpuHasAvx2(); }

float ChiSquaredF32(const float* p, const float* q, std::size_t n) {
  return CpuHasAvx2() ? ChiSquaredF32Avx2(p, q, n) : ChiSquaredF32Portable(p, q, n);
}

float ChiSquaredF16(const float* p, const std::uint16_t* q, std::size_t n) {
  return CpuHasAvx2() ? ChiSquaredF16Avx2(p, q, n) : ChiSquaredF16Portable(p, q, n);
}

void FloatsToHalves(const float* src, std::size_t n, std::uint16_t* dst) {
  if (CpuHasAvx2()) {
    FloatsToHalvesF16c(src, n, dst);
  } else {
    for (std::size_t i = 0; i < n; ++i) dst[i] = FloatToHalf(src[i]);
  }
}

#else

bool VectorKernelsActive() { return false; }

void FloatsToHalves(const float* src, std::size_t n, std::uint16_t* dst) {
  for (std::size_t i = 0; i < n; ++i) dst[i] = FloatToHalf(src[i]);
}

float ChiSquaredF32(const float* p, const float* q, std::size_t n) {
  return ChiSquaredF32Portable(p, q, n);
}

float ChiSquaredF16(const float* p, const std::uint16_t* q, std::size_t n) {
  return ChiSquaredF16Portable(p, q, n);
}

#endif

}  // namespace orthonet::kernels
