// Finds and opens one of orthonet's libtorch modules: the file named by its environment variable,
// else the one installed beside the program (../LIBDIR/orthonet/modules/ from its bin folder),
// else the build tree's. Shared by the classifier head and the CNN's libtorch engine.
#pragma once

#include <string>

#include "orthonet/core/status.h"

namespace orthonet {

struct ModuleLocation {
  const char* env = nullptr;  // a variable that, when set, is the only path tried
  std::string relative;       // the installed module, relative to the program's PREFIX
  std::string build;          // the build tree's module
  const char* symbol = nullptr;
  std::string missing;  // the start of the error when none loads, ending with what to install
};

struct LoadedModule {
  void* entry = nullptr;  // the address of `symbol`
  std::string path;
};

// The module stays loaded for the life of the process. FAILED_PRECONDITION with `missing`, the
// paths tried and dlopen's reasons when none loads.
StatusOr<LoadedModule> LoadModule(const ModuleLocation& where);

}  // namespace orthonet
