// The cleanup's setting keys (cleanup_*), typed once: orthonetd's configuration and orthonet-eval's
// flags (--cleanup-max-points for cleanup_max_points) parse and document them from this table.
#pragma once

#include <vector>

#include "orthonet/core/geometry/object_cleanup.h"
#include "orthonet/core/settings/setting_keys.h"

namespace orthonet {

using CleanupKey = settings::KeysOf<CleanupOptions>::Key;

// In the order --help lists them.
const std::vector<CleanupKey>& CleanupKeys();

}  // namespace orthonet
