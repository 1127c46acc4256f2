#include "orthonet/core/encoders/pooling.h"

#include <algorithm>

namespace orthonet {

const char* PoolingName(Pooling p) {
  switch (p) {
    case Pooling::kMax:
      return "max";
    case Pooling::kAvg:
      return "avg";
    case Pooling::kConcat:
      return "concat";
  }
  return "?";
}

StatusOr<Pooling> ParsePooling(const std::string& name) {
  for (Pooling p : {Pooling::kMax, Pooling::kAvg, Pooling::kConcat}) {
    if (name == PoolingName(p)) return p;
  }
  return InvalidArgument("unknown pooling '" + name + "' (use max, avg or concat)");
}

std::size_t PooledDimension(Pooling p, std::size_t dim, std::size_t views) {
  return p == Pooling::kConcat ? dim * views : dim;
}

std::vector<float> Pool(Pooling p, std::span<const float> views, std::size_t dim) {
  const std::size_t count = dim ? views.size() / dim : 0;
  if (p == Pooling::kConcat) return {views.begin(), views.end()};
  std::vector<float> out(views.begin(), views.begin() + static_cast<std::ptrdiff_t>(dim));
  for (std::size_t v = 1; v < count; ++v) {
    const float* f = views.data() + v * dim;
    for (std::size_t i = 0; i < dim; ++i) {
      out[i] = p == Pooling::kMax ? std::max(out[i], f[i]) : out[i] + f[i];
    }
  }
  if (p == Pooling::kAvg && count > 0) {
    for (float& x : out) x /= static_cast<float>(count);
  }
  return out;
}

}  // namespace orthonet
