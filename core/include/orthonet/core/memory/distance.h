// Distances between descriptors for nearest-neighbour search.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace orthonet {

enum class DistanceKind {
  kChiSquared,     // paper eq. 5: 1/2 sum (p-q)^2 / (p+q); bins with p+q = 0 contribute 0
  kL2,             // Euclidean
  kJensenShannon,  // JS divergence of the two vectors, each normalised to sum 1 (natural log)
  kCosine,         // 1 - cos(angle between p and q)
};

float ChiSquaredDistance(const float* p, const float* q, std::size_t n);
float L2Distance(const float* p, const float* q, std::size_t n);
float JensenShannonDistance(const float* p, const float* q, std::size_t n);
float CosineDistance(const float* p, const float* q, std::size_t n);
float ComputeDistance(DistanceKind kind, const float* p, const float* q, std::size_t n);

const char* DistanceName(DistanceKind kind);
std::optional<DistanceKind> ParseDistance(std::string_view name);

}  // namespace orthonet
