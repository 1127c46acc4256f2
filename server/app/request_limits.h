// Limits on the names a request carries, one value for all of them (the proto's comments and
// docs/api.md quote it).
#pragma once

#include <cstddef>
#include <string>

namespace orthonet {

// The longest request_id and backup file name accepted, and the longest client name
// (x-orthonet-client metadata) that logs and stored views keep: longer ones are cut.
inline constexpr std::size_t kMaxNameLength = 128;
inline const std::string kMaxNameLengthText = std::to_string(kMaxNameLength);

}  // namespace orthonet
