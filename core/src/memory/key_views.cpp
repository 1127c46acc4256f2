#include "orthonet/core/memory/key_views.h"

#include <algorithm>
#include <limits>

namespace orthonet {

std::vector<std::size_t> SelectKeyViews(std::span<const std::span<const float>> descriptors,
                                        DistanceKind distance, std::size_t max_views) {
  std::vector<std::size_t> picked;
  if (descriptors.empty() || max_views == 0) return picked;
  // Distance of every view to its nearest picked view.
  std::vector<float> to_picked(descriptors.size(), std::numeric_limits<float>::infinity());
  std::size_t next = 0;
  while (picked.size() < max_views) {
    picked.push_back(next);
    const std::span<const float> p = descriptors[next];
    float farthest = 0;
    std::size_t far = next;
    for (std::size_t i = 0; i < descriptors.size(); ++i) {
      const float d = descriptors[i].size() == p.size()
                          ? ComputeDistance(distance, descriptors[i].data(), p.data(), p.size())
                          : std::numeric_limits<float>::infinity();
      to_picked[i] = std::min(to_picked[i], d);
      if (to_picked[i] > farthest) {
        farthest = to_picked[i];
        far = i;
      }
    }
    if (!(farthest > 0)) break;  // every view is a copy of a picked one
    next = far;
  }
  std::sort(picked.begin(), picked.end());
  return picked;
}

}  // namespace orthonet
