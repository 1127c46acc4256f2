// Files under ../shared (models, datasets, golden vectors); SharedDir() says where that is.
#pragma once

#include <string>

#include "build_paths.h"

namespace orthonet::testing {

inline std::string SharedPath(const std::string& relative) { return SharedDir() + "/" + relative; }

inline std::string ModelNetPath(const std::string& relative) {
  return SharedPath("datasets/modelnet10/" + relative);
}

}  // namespace orthonet::testing
