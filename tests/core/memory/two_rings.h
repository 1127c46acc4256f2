// A synthetic memory whose geometry is known, for the open-set and track tests: L2 on 2-D points,
// category "a" around (0, 0) and "b" around (10, 0), each a ring of radius ~1.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "orthonet/core/memory/instance_memory.h"

namespace orthonet::testing {

inline InstanceMemory TwoRings(int per_category) {
  InstanceMemory m(2, DistanceKind::kL2);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> jitter(-0.1f, 0.1f);
  std::uint64_t id = 1;
  for (int i = 0; i < per_category; ++i) {
    const float t = 6.2831853f * static_cast<float>(i) / static_cast<float>(per_category);
    m.Add(id++, "a", std::vector<float>{std::cos(t) + jitter(rng), std::sin(t) + jitter(rng)});
    m.Add(id++, "b", std::vector<float>{10 + std::cos(t) + jitter(rng), std::sin(t) + jitter(rng)});
  }
  return m;
}

}  // namespace orthonet::testing
