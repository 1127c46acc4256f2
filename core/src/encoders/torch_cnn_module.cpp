#include "encoders/torch_cnn_module.h"

#include <mutex>

#include "modules/module_loader.h"

namespace orthonet {

StatusOr<const TorchCnnBackend*> LoadTorchCnnBackend() {
  static std::once_flag once;
  static StatusOr<const TorchCnnBackend*> loaded = Internal("not loaded");
  std::call_once(once, [] {
#ifdef ORTHONET_TORCH_CNN_MODULE_BUILD
    StatusOr<LoadedModule> module =
        LoadModule({.env = "ORTHONET_TORCH_CNN_MODULE",
                    .relative = ORTHONET_TORCH_CNN_MODULE_RELATIVE,
                    .build = ORTHONET_TORCH_CNN_MODULE_BUILD,
                    .symbol = kTorchCnnSymbol,
                    .missing = "the libtorch CNN engine needs its module, which could not be "
                               "loaded: install the orthonet-classifier package, which brings "
                               "libtorch1.13"});
    if (!module.ok()) {
      loaded = module.status();
      return;
    }
    using Entry = const TorchCnnBackend* (*)();
    loaded = reinterpret_cast<Entry>(module->entry)();
#else
    // The fuzz tree builds core alone, without libtorch.
    loaded = FailedPrecondition("this build has no libtorch CNN engine");
#endif
  });
  return loaded;
}

}  // namespace orthonet
