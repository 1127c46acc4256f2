// Where orthonetd finds its CNN model: the configured path alone when set, else the first folder
// holding the default file; a miss names every place it looked and the way out (encoder = good).
#include "daemon/model_locator.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace orthonet {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class ModelLocator : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("orthonet_model_locator_" + std::to_string(::getpid()));
    fs::create_directories(root_ / "a");
    fs::create_directories(root_ / "b");
    fs::create_directories(root_ / "c");
  }
  void TearDown() override { fs::remove_all(root_); }
  std::string Put(const std::string& folder) {
    const fs::path file = root_ / folder / kDefaultModelFile;
    std::ofstream(file) << "onnx";
    return file.string();
  }
  ModelFolder Folder(const std::string& name) { return {(root_ / name).string(), name}; }
  fs::path root_;
};

TEST_F(ModelLocator, TakesTheFirstFolderThatHoldsTheModel) {
  Put("b");
  const std::string in_c = Put("c");
  StatusOr<std::string> found = LocateModel("", {Folder("a"), Folder("c"), Folder("b")});
  ASSERT_TRUE(found.ok()) << found.status().ToString();
  EXPECT_EQ(*found, in_c);
}

TEST_F(ModelLocator, AConfiguredPathIsTakenAsItIsAndNothingElseIsTried) {
  const std::string in_a = Put("a");
  const std::string other = (root_ / "b" / "other.onnx").string();
  std::ofstream(other) << "onnx";
  StatusOr<std::string> found = LocateModel(other, {Folder("a")});
  ASSERT_TRUE(found.ok());
  EXPECT_EQ(*found, other);
  // A configured file that is missing is an error even though a folder holds the default.
  StatusOr<std::string> missing = LocateModel((root_ / "nope.onnx").string(), {Folder("a")});
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(missing.status().message(), HasSubstr("nope.onnx is not a readable file"));
  EXPECT_THAT(missing.status().message(), HasSubstr("encoder = good"));
}

TEST_F(ModelLocator, AMissNamesEveryPlaceLookedAtAndHowToRunWithoutAModel) {
  StatusOr<std::string> found =
      LocateModel("", {{"", "$ORTHONET_MODEL_DIR is not set"}, Folder("a"), Folder("b")});
  EXPECT_EQ(found.status().code(), StatusCode::kNotFound);
  const std::string m = found.status().message();  // status() is a copy
  EXPECT_THAT(m, HasSubstr("$ORTHONET_MODEL_DIR is not set"));
  EXPECT_THAT(m, HasSubstr((root_ / "a" / kDefaultModelFile).string()));
  EXPECT_THAT(m, HasSubstr((root_ / "b" / kDefaultModelFile).string()));
  EXPECT_THAT(m, HasSubstr("encoder = good"));
  // A folder is not the model file.
  fs::create_directories(root_ / "a" / kDefaultModelFile);
  EXPECT_FALSE(LocateModel("", {Folder("a")}).ok());
}

TEST(DefaultModelFolders, EnvironmentFirstThenShareBesideTheExecutablesFolder) {
  ::setenv("ORTHONET_MODEL_DIR", "/somewhere/models", 1);
  std::vector<ModelFolder> folders = DefaultModelFolders();
  ASSERT_EQ(folders.size(), 2u);
  EXPECT_EQ(folders[0].path, "/somewhere/models");
  // This test binary is build/tests/server/orthonet_server_tests: share/ beside tests/.
  const fs::path exe = fs::read_symlink("/proc/self/exe");
  EXPECT_EQ(
      folders[1].path,
      (exe.parent_path().parent_path() / "share/orthonet/models").lexically_normal().string());
  ::unsetenv("ORTHONET_MODEL_DIR");
  folders = DefaultModelFolders();
  ASSERT_EQ(folders.size(), 2u);
  EXPECT_EQ(folders[0].path, "");
  EXPECT_THAT(folders[0].what, HasSubstr("not set"));
}

}  // namespace
}  // namespace orthonet
