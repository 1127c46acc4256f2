#include "classifier_module.h"

#include <mutex>
#include <string>

#include "modules/module_loader.h"

namespace orthonet {

std::string& LoadedModulePath() {
  static std::string path;
  return path;
}

StatusOr<const ClassifierBackend*> LoadClassifierBackend() {
  static std::once_flag once;
  static StatusOr<const ClassifierBackend*> loaded = Internal("not loaded");
  std::call_once(once, [] {
    StatusOr<LoadedModule> module = LoadModule(
        {.env = "ORTHONET_CLASSIFIER_MODULE",
         .relative = ORTHONET_CLASSIFIER_MODULE_RELATIVE,
         .build = ORTHONET_CLASSIFIER_MODULE_BUILD,
         .symbol = kBackendSymbol,
         .missing = "the trained classifier needs its libtorch module, which could not be loaded: "
                    "install the orthonet-classifier package, which brings libtorch1.13"});
    if (!module.ok()) {
      loaded = module.status();
      return;
    }
    using Entry = const ClassifierBackend* (*)();
    loaded = reinterpret_cast<Entry>(module->entry)();
    LoadedModulePath() = module->path;
  });
  return loaded;
}

}  // namespace orthonet
