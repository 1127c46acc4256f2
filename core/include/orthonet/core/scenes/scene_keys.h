// The scene segmentation's setting keys (scene_*), typed once: orthonetd's configuration and
// orthonet-eval scenes' flags (--scene-min-height for scene_min_height) parse and document them.
#pragma once

#include <vector>

#include "orthonet/core/scenes/scene_segmentation.h"
#include "orthonet/core/settings/setting_keys.h"

namespace orthonet {

using SceneKey = settings::KeysOf<SceneOptions>::Key;

// In the order --help lists them.
const std::vector<SceneKey>& SceneKeys();

}  // namespace orthonet
