// Views for the storage tests: a descriptor and a raw cloud made from one number.
#pragma once

#include <cstddef>

#include "orthonet/storage/memory_store.h"

namespace orthonet::testing {

inline NewView View(float seed, std::size_t points = 4) {
  NewView v;
  v.descriptor = {seed, 1 - seed, 0.5f};
  for (std::size_t i = 0; i < points * 3; ++i) v.xyz.push_back(seed + static_cast<float>(i));
  v.frame_id = "camera";
  return v;
}

}  // namespace orthonet::testing
