// A fresh, empty folder per test (named after the test and the process), for databases and logs.
// It is removed when its test ends, unless the test failed: then it is kept for its logs.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

namespace orthonet::testing {

// Removes the folders a test made once it has ended (its fixture, and with it any daemon it ran,
// destroyed by then) and passed or was skipped.
class TestDirRemover : public ::testing::EmptyTestEventListener {
 public:
  void Add(std::filesystem::path dir) { dirs_.push_back(std::move(dir)); }
  void OnTestEnd(const ::testing::TestInfo& info) override {
    if (!info.result()->Failed()) {
      for (const auto& dir : dirs_) {
        std::error_code ec;
        std::filesystem::remove_all(dir, ec);
      }
    }
    dirs_.clear();
  }

 private:
  std::vector<std::filesystem::path> dirs_;
};

inline std::filesystem::path FreshTestDir(const std::string& prefix) {
  // Registered on first use; gtest owns and deletes it.
  static TestDirRemover* remover = [] {
    auto* r = new TestDirRemover;
    ::testing::UnitTest::GetInstance()->listeners().Append(r);
    return r;
  }();
  // A parameterised test's name holds a '/' ("Name/sqlite"): kept, it would make the folder a
  // subfolder, and removing it would leave its parent behind in /tmp.
  std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::replace(test.begin(), test.end(), '/', '_');
  const auto dir = std::filesystem::temp_directory_path() /
                   (prefix + "_" + std::to_string(::getpid()) + "_" + test);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  remover->Add(dir);
  return dir;
}

}  // namespace orthonet::testing
