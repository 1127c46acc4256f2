// Who answers Recognize (config `classifier`): the instance memory, the trained classifier head
// over it (classifier_head.h), or the head when there is one.
#pragma once

#include <string>

#include "orthonet/core/status.h"

namespace orthonet {

enum class ClassifierMode {
  kMemory,  // the instance memory alone (a stored head is not used)
  kHead,    // the head for its categories; Recognize fails while there is no usable head
  kAuto,    // the head for its categories when there is a usable one, else the memory
};
const char* ClassifierModeName(ClassifierMode mode);
StatusOr<ClassifierMode> ParseClassifierMode(const std::string& name);

}  // namespace orthonet
