// Where tests find ../shared (models, datasets, golden vectors): $ORTHONET_SHARED_DIR, else the
// path fixed at configure time (the shared/ folder beside the checkout).
#pragma once

#include <cstdlib>
#include <string>

namespace orthonet::testing {

inline std::string SharedPath(const std::string& relative) {
  const char* env = std::getenv("ORTHONET_SHARED_DIR");
  return std::string(env ? env : ORTHONET_SHARED_DIR) + "/" + relative;
}

inline std::string ModelNetPath(const std::string& relative) {
  return SharedPath("datasets/modelnet10/" + relative);
}

}  // namespace orthonet::testing
