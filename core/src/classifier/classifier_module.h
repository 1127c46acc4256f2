// Finds and loads the classifier's backend module once per process: $ORTHONET_CLASSIFIER_MODULE,
// else the installed module when the program runs from the install prefix, else the build
// tree's (both paths are set at configure time).
#pragma once

#include "classifier_backend.h"

namespace orthonet {

// FAILED_PRECONDITION naming the paths tried and dlopen's reason when no module loads.
StatusOr<const ClassifierBackend*> LoadClassifierBackend();

}  // namespace orthonet
