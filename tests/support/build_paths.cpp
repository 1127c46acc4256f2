#include "build_paths.h"

#include <cstdlib>

namespace orthonet::testing {
namespace {

std::string FromEnvironment(const char* name, const char* configured) {
  const char* value = std::getenv(name);
  return (value != nullptr && *value != '\0') ? value : configured;
}

}  // namespace

std::string SharedDir() { return FromEnvironment("ORTHONET_SHARED_DIR", ORTHONET_SHARED_DIR); }

std::string OrthonetdPath() { return FromEnvironment("ORTHONET_TEST_ORTHONETD", ORTHONETD_BUILT); }

}  // namespace orthonet::testing
