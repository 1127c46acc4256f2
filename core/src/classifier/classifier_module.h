// Finds and loads the classifier's backend module once per process: $ORTHONET_CLASSIFIER_MODULE,
// else the one installed beside the program (../LIBDIR/orthonet/modules/ from its bin folder), else
// the build tree's.
#pragma once

#include <string>

#include "classifier_backend.h"

namespace orthonet {

// FAILED_PRECONDITION naming the paths tried and dlopen's reason when no module loads.
StatusOr<const ClassifierBackend*> LoadClassifierBackend();
// The module's path once loaded, else empty.
std::string& LoadedModulePath();

}  // namespace orthonet
