#include "orthonet/core/memory/distance.h"

#include <algorithm>
#include <cmath>

#include "memory/distance_kernels.h"

namespace orthonet {

float ChiSquaredDistance(const float* p, const float* q, std::size_t n) {
  // Descriptors are non-negative; a bin empty in both contributes nothing (see the kernels).
  return kernels::ChiSquaredF32(p, q, n);
}

float L2Distance(const float* p, const float* q, std::size_t n) {
  float sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float d = p[i] - q[i];
    sum += d * d;
  }
  return std::sqrt(sum);
}

float JensenShannonDistance(const float* p, const float* q, std::size_t n) {
  double sp = 0, sq = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sp += p[i];
    sq += q[i];
  }
  if (sp <= 0 || sq <= 0) return sp == sq ? 0.0f : static_cast<float>(std::log(2.0));
  double js = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = p[i] / sp, b = q[i] / sq, m = 0.5 * (a + b);
    if (a > 0) js += 0.5 * a * std::log(a / m);
    if (b > 0) js += 0.5 * b * std::log(b / m);
  }
  return static_cast<float>(std::max(0.0, js));
}

float CosineDistance(const float* p, const float* q, std::size_t n) {
  double pq = 0, pp = 0, qq = 0;
  for (std::size_t i = 0; i < n; ++i) {
    pq += static_cast<double>(p[i]) * q[i];
    pp += static_cast<double>(p[i]) * p[i];
    qq += static_cast<double>(q[i]) * q[i];
  }
  if (pp <= 0 || qq <= 0) return pp == qq ? 0.0f : 1.0f;
  return static_cast<float>(std::max(0.0, 1.0 - pq / std::sqrt(pp * qq)));
}

float ComputeDistance(DistanceKind kind, const float* p, const float* q, std::size_t n) {
  switch (kind) {
    case DistanceKind::kChiSquared:
      return ChiSquaredDistance(p, q, n);
    case DistanceKind::kL2:
      return L2Distance(p, q, n);
    case DistanceKind::kJensenShannon:
      return JensenShannonDistance(p, q, n);
    case DistanceKind::kCosine:
      return CosineDistance(p, q, n);
  }
  return 0;
}

const char* DistanceName(DistanceKind kind) {
  switch (kind) {
    case DistanceKind::kChiSquared:
      return "chi2";
    case DistanceKind::kL2:
      return "l2";
    case DistanceKind::kJensenShannon:
      return "js";
    case DistanceKind::kCosine:
      return "cosine";
  }
  return "?";
}

std::optional<DistanceKind> ParseDistance(std::string_view name) {
  if (name == "chi2" || name == "chi-squared") return DistanceKind::kChiSquared;
  if (name == "l2") return DistanceKind::kL2;
  if (name == "js") return DistanceKind::kJensenShannon;
  if (name == "cosine") return DistanceKind::kCosine;
  return std::nullopt;
}

}  // namespace orthonet
