// A track's key views: the few of its views that a Teach stores. Consecutive frames of an object
// turning are near-identical, and storing all of them fills the memory with copies that win no
// query the others would lose, while crowding the category's local mean with one instance. Key
// views are picked by farthest-point sampling in descriptor space: the first view, then again and
// again the view farthest from every view picked so far, so that they cover how different the
// track's views are; a view identical to a picked one is never picked. The count was chosen on
// validation: docs/results/tracks.md.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "orthonet/core/memory/distance.h"

namespace orthonet {

// Indices (ascending) of at most `max_views` of `descriptors` (all of one size).
std::vector<std::size_t> SelectKeyViews(std::span<const std::span<const float>> descriptors,
                                        DistanceKind distance, std::size_t max_views);

}  // namespace orthonet
