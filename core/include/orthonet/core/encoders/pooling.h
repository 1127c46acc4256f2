// Element-wise pooling of the three view features into one object descriptor (paper Fig. 2):
// max (the paper's default), average, or concatenation (keeps which view saw what).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "orthonet/core/status.h"

namespace orthonet {

enum class Pooling { kMax, kAvg, kConcat };
const char* PoolingName(Pooling p);
StatusOr<Pooling> ParsePooling(const std::string& name);

// Descriptor size for views of `dim` features each.
std::size_t PooledDimension(Pooling p, std::size_t dim, std::size_t views = 3);

// views: `count` feature vectors of `dim` floats each, one after another.
std::vector<float> Pool(Pooling p, std::span<const float> views, std::size_t dim);

}  // namespace orthonet
