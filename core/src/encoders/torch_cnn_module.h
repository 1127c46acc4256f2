// Loads the CNN's libtorch engine module once per process (modules/module_loader.h):
// $ORTHONET_TORCH_CNN_MODULE, else the installed one, else the build tree's.
#pragma once

#include "encoders/torch_cnn_backend.h"

namespace orthonet {

// FAILED_PRECONDITION naming the package, the paths tried and dlopen's reasons when none loads.
StatusOr<const TorchCnnBackend*> LoadTorchCnnBackend();

}  // namespace orthonet
