// The calibrated open set's setting keys (unknown_quantile, unknown_margin, unknown_neighbours),
// typed once: orthonetd's configuration and orthonet-eval's flags (--unknown-quantile for
// unknown_quantile) parse and document them from this table.
#pragma once

#include <vector>

#include "orthonet/core/memory/open_set.h"
#include "orthonet/core/settings/setting_keys.h"

namespace orthonet {

using OpenSetKey = settings::KeysOf<OpenSetOptions>::Key;

// In the order --help lists them.
const std::vector<OpenSetKey>& OpenSetKeys();

}  // namespace orthonet
