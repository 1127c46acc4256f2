#include "app/classifier_mode.h"

namespace orthonet {

const char* ClassifierModeName(ClassifierMode mode) {
  switch (mode) {
    case ClassifierMode::kMemory:
      return "memory";
    case ClassifierMode::kHead:
      return "head";
    case ClassifierMode::kAuto:
      return "auto";
  }
  return "?";
}

StatusOr<ClassifierMode> ParseClassifierMode(const std::string& name) {
  if (name == "memory") return ClassifierMode::kMemory;
  if (name == "head") return ClassifierMode::kHead;
  if (name == "auto") return ClassifierMode::kAuto;
  return InvalidArgument("classifier must be memory, head or auto, not '" + name + "'");
}

}  // namespace orthonet
