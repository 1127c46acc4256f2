#include "orthonet/core/distance.h"

#include <cmath>

namespace orthonet {

float ChiSquaredDistance(const float* p, const float* q, std::size_t n) {
  float sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float s = p[i] + q[i];
    const float d = p[i] - q[i];
    // Descriptors are non-negative; a bin empty in both contributes nothing.
    sum += s > 0 ? d * d / s : 0.0f;
  }
  return 0.5f * sum;
}

float L2Distance(const float* p, const float* q, std::size_t n) {
  float sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float d = p[i] - q[i];
    sum += d * d;
  }
  return std::sqrt(sum);
}

float ComputeDistance(DistanceKind kind, const float* p, const float* q, std::size_t n) {
  switch (kind) {
    case DistanceKind::kChiSquared: return ChiSquaredDistance(p, q, n);
    case DistanceKind::kL2: return L2Distance(p, q, n);
  }
  return 0;
}

const char* DistanceName(DistanceKind kind) {
  switch (kind) {
    case DistanceKind::kChiSquared: return "chi2";
    case DistanceKind::kL2: return "l2";
  }
  return "?";
}

std::optional<DistanceKind> ParseDistance(std::string_view name) {
  if (name == "chi2" || name == "chi-squared") return DistanceKind::kChiSquared;
  if (name == "l2") return DistanceKind::kL2;
  return std::nullopt;
}

}  // namespace orthonet
