// Descriptor: what an encoder makes of one object, and what the memory stores and compares.
#pragma once

#include <vector>

namespace orthonet {

using Descriptor = std::vector<float>;

}  // namespace orthonet
