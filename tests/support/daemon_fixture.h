// A gtest fixture holding one real orthonetd (tests/support/daemon_process.h) with its database in
// a fresh folder, and a client for it. The daemon's log is printed when a test failed; the folder
// is removed afterwards. For suites linked with the client library.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "daemon_process.h"
#include "orthonet/client/client.h"
#include "test_dir.h"

namespace orthonet::testing {

class DaemonFixture : public ::testing::Test {
 protected:
  explicit DaemonFixture(std::string prefix) : prefix_(std::move(prefix)) {}

  void SetUp() override {
    dir_ = FreshTestDir(prefix_);
    daemon_ = std::make_unique<DaemonProcess>(
        testing::OrthonetdPath(), (dir_ / "memory.db").string(), (dir_ / "orthonetd.log").string());
  }
  void TearDown() override {
    if (HasFailure()) std::cerr << "---- orthonetd log ----\n" << daemon_->Log();
    client_.reset();
    daemon_.reset();
  }
  // Starts the daemon with `flags` and connects `client_` once it serves; its calls wait up to
  // kDaemonWait unless `options` says otherwise.
  void Start(const std::vector<std::string>& flags = {},
             ClientOptions options = {.timeout = kDaemonWait}) {
    daemon_->Start(flags);
    ASSERT_TRUE(daemon_->WaitServing()) << daemon_->Log();
    client_ = std::make_unique<Client>(daemon_->target(), std::move(options));
  }

  std::filesystem::path dir_;
  std::unique_ptr<DaemonProcess> daemon_;
  std::unique_ptr<Client> client_;

 private:
  std::string prefix_;
};

}  // namespace orthonet::testing
