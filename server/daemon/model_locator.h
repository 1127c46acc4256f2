// Where orthonetd finds the CNN's model when cnn_model is not set: so that a packaged daemon, a
// `cmake --install`ed one and one run from the build tree all start OrthographicNet with no
// setting at all.
#pragma once

#include <string>
#include <vector>

#include "orthonet/core/status.h"

namespace orthonet {

// The file every search folder is asked for: the shared MobileNet-v2 (float32, batched, its
// 1280-d `feature` output; provenance in the models folder's README.md).
inline constexpr char kDefaultModelFile[] = "mobilenetv2-12-int8-dequant-f32.onnx";

// One place looked at, and why it is on the list (printed when nothing is found). An empty
// path is a place that could not be looked at (an unset variable): only `what` is printed.
struct ModelFolder {
  std::string path;
  std::string what;
};

// The folders, in order: $ORTHONET_MODEL_DIR (when set), then share/orthonet/models beside the
// folder of the running executable: /usr/bin/orthonetd -> /usr/share/orthonet/models (the
// package), /usr/local/bin -> /usr/local/share/... (`cmake --install`), and
// build/server/orthonetd -> build/share/orthonet/models (the build tree's copy).
std::vector<ModelFolder> DefaultModelFolders();

// `configured` (cnn_model) when it is set: it must be a readable file, and nothing else is
// tried. Otherwise the first folder of `folders` holding kDefaultModelFile. NOT_FOUND says every
// place it looked and how to run without a model (encoder = good).
StatusOr<std::string> LocateModel(const std::string& configured,
                                  const std::vector<ModelFolder>& folders);

}  // namespace orthonet
