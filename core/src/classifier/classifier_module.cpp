#include "classifier_module.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

namespace orthonet {
namespace {

std::vector<std::string> Candidates() {
  if (const char* env = std::getenv("ORTHONET_CLASSIFIER_MODULE"); env && *env) return {env};
  std::vector<std::string> out;
  // Installed: PREFIX/bin/orthonetd and PREFIX/LIBDIR/orthonet/modules/MODULE, wherever PREFIX is.
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    out.push_back((exe.parent_path().parent_path() / ORTHONET_CLASSIFIER_MODULE_RELATIVE)
                      .lexically_normal()
                      .string());
  }
  out.push_back(ORTHONET_CLASSIFIER_MODULE_BUILD);  // the build tree's
  return out;
}

}  // namespace

std::string& LoadedModulePath() {
  static std::string path;
  return path;
}

StatusOr<const ClassifierBackend*> LoadClassifierBackend() {
  static std::once_flag once;
  static StatusOr<const ClassifierBackend*> loaded = Internal("not loaded");
  std::call_once(once, [] {
    std::string tried;
    for (const std::string& path : Candidates()) {
      // Kept loaded for the life of the process (models point into it).
      void* module = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!module) {
        tried += "\n  " + path + ": " + dlerror();
        continue;
      }
      using Entry = const ClassifierBackend* (*)();
      auto entry = reinterpret_cast<Entry>(dlsym(module, kBackendSymbol));
      if (!entry) {
        tried += "\n  " + path + ": no " + kBackendSymbol;
        continue;
      }
      loaded = entry();
      LoadedModulePath() = path;
      return;
    }
    loaded = FailedPrecondition(
        "the trained classifier needs its libtorch module, which could not be loaded "
        "(install the orthonet-classifier package, which brings libtorch1.13, or set "
        "ORTHONET_CLASSIFIER_MODULE); tried:" +
        tried);
  });
  return loaded;
}

}  // namespace orthonet
