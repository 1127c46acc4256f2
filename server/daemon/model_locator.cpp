#include "daemon/model_locator.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <system_error>

namespace orthonet {
namespace {

namespace fs = std::filesystem;

bool Readable(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return false;
  return std::ifstream(file, std::ios::binary).good();
}

}  // namespace

std::vector<ModelFolder> DefaultModelFolders() {
  std::vector<ModelFolder> folders;
  const char* dir = std::getenv("ORTHONET_MODEL_DIR");
  if (dir != nullptr && *dir != '\0') {
    folders.push_back({dir, "$ORTHONET_MODEL_DIR"});
  } else {
    folders.push_back({"", "$ORTHONET_MODEL_DIR is not set"});
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path share = (exe.parent_path().parent_path() / "share/orthonet/models");
    folders.push_back({share.lexically_normal().string(),
                       "the install prefix's (or the build tree's) share/orthonet/models"});
  }
  return folders;
}

StatusOr<std::string> LocateModel(const std::string& configured,
                                  const std::vector<ModelFolder>& folders) {
  if (!configured.empty()) {
    if (Readable(configured)) return configured;
    return NotFound("cnn_model = " + configured +
                    " is not a readable file; give the path of an ONNX model, leave cnn_model "
                    "unset to use the installed MobileNet-v2, or run without a model: "
                    "encoder = good (--encoder good)");
  }
  std::string looked;
  for (const ModelFolder& folder : folders) {
    if (folder.path.empty()) {
      looked += "\n  " + folder.what;
      continue;
    }
    const fs::path file = fs::path(folder.path) / kDefaultModelFile;
    if (Readable(file)) return file.string();
    looked += "\n  " + file.string() + " (" + folder.what + ")";
  }
  return NotFound(
      "encoder = cnn needs the model " + std::string(kDefaultModelFile) +
      " and found it nowhere:" + looked +
      "\nInstall the orthonet package (it ships /usr/share/orthonet/models), point "
      "ORTHONET_MODEL_DIR at a folder holding the file or cnn_model at the file itself, or run "
      "without a model: encoder = good (--encoder good)");
}

}  // namespace orthonet
