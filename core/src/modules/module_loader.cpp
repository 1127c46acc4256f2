#include "modules/module_loader.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <vector>

namespace orthonet {
namespace {

std::vector<std::string> Candidates(const ModuleLocation& where) {
  if (const char* env = std::getenv(where.env); env && *env) return {env};
  std::vector<std::string> out;
  // Installed: PREFIX/bin/orthonetd and PREFIX/LIBDIR/orthonet/modules/MODULE, wherever PREFIX is.
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec && !where.relative.empty()) {
    out.push_back((exe.parent_path().parent_path() / where.relative).lexically_normal().string());
  }
  if (!where.build.empty()) out.push_back(where.build);
  return out;
}

}  // namespace

StatusOr<LoadedModule> LoadModule(const ModuleLocation& where) {
  std::string tried;
  for (const std::string& path : Candidates(where)) {
    void* module = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!module) {
      tried += "\n  " + path + ": " + dlerror();
      continue;
    }
    void* entry = dlsym(module, where.symbol);
    if (!entry) {
      tried += "\n  " + path + ": no " + where.symbol;
      continue;
    }
    return LoadedModule{entry, path};
  }
  return FailedPrecondition(where.missing + ", or set " + where.env + "; tried:" + tried);
}

}  // namespace orthonet
