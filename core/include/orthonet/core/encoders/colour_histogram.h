// The colour cue: a histogram of the object's point colours in HSV, for objects whose shapes a
// depth camera cannot tell apart (an apple and a ball are both 8 cm spheres). Chromatic points
// vote for one of 12 hues (split between the two nearest, so a hue on a bin edge does not flip)
// times 2 saturations; grey points (low saturation or dark) for one of 4 brightness levels.
#pragma once

#include <cstddef>

#include "orthonet/core/encoders/descriptor.h"
#include "orthonet/core/geometry/cloud.h"

namespace orthonet {

inline constexpr std::size_t kColourHues = 12, kColourSaturations = 2, kColourGreys = 4;
inline constexpr std::size_t kColourBins = kColourHues * kColourSaturations + kColourGreys;

// kColourBins values summing to `weight`; all zero when the cloud has no colour (the memory then
// compares it on shape alone: DescriptorMatrix's cue).
Descriptor ColourHistogram(const PointCloud& cloud, float weight);

}  // namespace orthonet
