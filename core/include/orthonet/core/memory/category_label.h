// Rules for category labels: short, printable, safe in logs, file names and shells.
#pragma once

#include <string_view>

#include "orthonet/core/status.h"

namespace orthonet {

inline constexpr std::size_t kMaxLabelLength = 64;
// The answer for objects the memory does not know; it cannot be taught as a category.
inline constexpr std::string_view kUnknownLabel = "unknown";

// 1 to 64 characters from [A-Za-z0-9_-.:/ ], no leading or trailing space, not "unknown".
Status ValidateCategoryLabel(std::string_view label);

}  // namespace orthonet
