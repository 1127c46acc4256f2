// Security options of orthonetd through the real binary and the real client: bearer tokens with
// two roles (UNAUTHENTICATED, PERMISSION_DENIED), TLS (a plaintext client cannot talk to a TLS
// port), and mutual TLS (a client without a certificate is refused). Certificates are made for
// the test with the openssl command-line tool.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <thread>

#include "daemon_process.h"
#include "orthonet/client/client.h"
#include "shared_data.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr const char* kRecognizeToken = "robot-0123456789abcdef";
constexpr const char* kManageToken = "operator-fedcba9876543210";

class SecurityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::FreshTestDir("orthonet_sec");
    daemon_ = std::make_unique<testing::DaemonProcess>(
        testing::OrthonetdPath(), (dir_ / "memory.db").string(), (dir_ / "orthonetd.log").string());
    ASSERT_TRUE(
        CloudFromPcdFile(testing::ModelNetPath("chair/train/chair_0001.pcd"), &chair_, &error_))
        << error_;
  }
  void TearDown() override {
    if (HasFailure()) std::cerr << "---- orthonetd log ----\n" << daemon_->Log();
    daemon_.reset();
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::string Read(const std::string& name) const {
    std::ifstream in(Path(name));
    return {std::istreambuf_iterator<char>(in), {}};
  }
  void Run(const std::string& command) {
    const std::string line = "cd " + dir_.string() + " && (" + command + ") >/dev/null 2>&1";
    ASSERT_EQ(std::system(line.c_str()), 0) << command;
  }
  // A CA, and a certificate signed by it for `name` (valid for 127.0.0.1).
  void MakeCa() {
    Run("openssl req -x509 -newkey rsa:2048 -nodes -keyout ca.key -out ca.pem -days 1 "
        "-subj /CN=orthonet-test-ca");
  }
  void MakeCert(const std::string& name) {
    Run("printf 'subjectAltName=IP:127.0.0.1,DNS:localhost\\n' > san.ext && "
        "openssl req -newkey rsa:2048 -nodes -keyout " +
        name + ".key -out " + name + ".csr -subj /CN=" + name + " && openssl x509 -req -in " +
        name + ".csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 1 -extfile san.ext -out " +
        name + ".pem");
  }
  Client Connect(ClientOptions options) {
    options.timeout = std::chrono::seconds(5);
    return Client(daemon_->target(), options);
  }

  fs::path dir_;
  std::unique_ptr<testing::DaemonProcess> daemon_;
  v1::PointCloud chair_;
  std::string error_;
};

TEST_F(SecurityTest, TokensHaveTwoRolesCheckedPerRpc) {
  {
    std::ofstream tokens(Path("tokens"));
    tokens << "# role token\nrecognize " << kRecognizeToken << "\nmanage " << kManageToken
           << "  # the operator\n";
  }
  daemon_->Start({"--tokens-file", Path("tokens")});
  ASSERT_TRUE(daemon_->WaitServing()) << daemon_->Log();  // health needs no token

  Client anonymous = Connect({});
  auto none = anonymous.Recognize(chair_);
  EXPECT_EQ(none.status.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_THAT(none.status.error_message(), HasSubstr("authorization: Bearer"));
  Client wrong = Connect({.token = "not-a-valid-token-at-all"});
  EXPECT_EQ(wrong.Teach("chair", {chair_}).status.error_code(), grpc::StatusCode::UNAUTHENTICATED);

  Client robot = Connect({.token = kRecognizeToken});
  auto denied = robot.Teach("chair", {chair_});
  EXPECT_EQ(denied.status.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_THAT(denied.status.error_message(), HasSubstr("manage"));
  EXPECT_EQ(robot.ForgetCategory("chair").status.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(robot.Backup().status.error_code(), grpc::StatusCode::PERMISSION_DENIED);

  Client operator_ = Connect({.token = kManageToken});
  ASSERT_TRUE(operator_.Teach("chair", {chair_}).ok());
  auto seen = robot.Recognize(chair_);
  ASSERT_TRUE(seen.ok()) << seen.status.error_message();
  EXPECT_EQ(seen.response.category(), "chair");
  EXPECT_TRUE(robot.ListCategories().ok());
  EXPECT_TRUE(robot.GetMemoryInfo().ok());
  // The refused calls changed nothing.
  EXPECT_EQ(operator_.GetMemoryInfo().response.views(), 1u);
}

TEST_F(SecurityTest, SighupReloadsTheTokensAndABadFileKeepsTheOldOnes) {
  auto write_tokens = [&](const std::string& text) {
    std::ofstream tokens(Path("tokens"), std::ios::trunc);
    tokens << text;
  };
  write_tokens(std::string("manage ") + kManageToken + "\n");
  daemon_->Start({"--tokens-file", Path("tokens")});
  ASSERT_TRUE(daemon_->WaitServing()) << daemon_->Log();
  Client old_operator = Connect({.token = kManageToken});
  Client new_operator = Connect({.token = "rotated-token-0123456789"});
  ASSERT_TRUE(old_operator.GetMemoryInfo().ok());
  EXPECT_EQ(new_operator.GetMemoryInfo().status.error_code(), grpc::StatusCode::UNAUTHENTICATED);

  write_tokens("manage rotated-token-0123456789\n");
  ::kill(daemon_->pid(), SIGHUP);
  bool rotated = false;
  for (int i = 0; i < 1500 && !rotated; ++i) {  // up to 30 s
    rotated = new_operator.GetMemoryInfo().ok();
    if (!rotated) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(rotated) << daemon_->Log();
  EXPECT_EQ(old_operator.GetMemoryInfo().status.error_code(), grpc::StatusCode::UNAUTHENTICATED);

  write_tokens("manage short\n");
  ::kill(daemon_->pid(), SIGHUP);
  for (int i = 0; i < 1500 && daemon_->Log().find("keeping the old tokens") == std::string::npos;
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_THAT(daemon_->Log(), HasSubstr("SIGHUP: keeping the old tokens"));
  EXPECT_TRUE(new_operator.GetMemoryInfo().ok());
}

TEST_F(SecurityTest, RefusesABadTokensFile) {
  {
    std::ofstream tokens(Path("tokens"));
    tokens << "admin short\n";
  }
  daemon_->Start({"--tokens-file", Path("tokens")});
  EXPECT_EQ(daemon_->WaitExit(), 2);
  EXPECT_THAT(daemon_->Log(), HasSubstr("tokens:1: unknown role 'admin'"));
}

TEST_F(SecurityTest, TlsServesTlsClientsOnly) {
  MakeCa();
  MakeCert("server");
  daemon_->Start({"--tls-cert", Path("server.pem"), "--tls-key", Path("server.key")});
  // WaitServing speaks plaintext, so wait for the log line instead.
  for (int i = 0; i < 1200 && daemon_->Log().find("serving") == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // up to 60 s
  }
  ASSERT_THAT(daemon_->Log(), HasSubstr("serving"));
  ASSERT_THAT(daemon_->Log(), HasSubstr("TLS on"));
  Client tls = Connect({.tls_root_ca = Read("ca.pem")});
  auto taught = tls.Teach("chair", {chair_});
  ASSERT_TRUE(taught.ok()) << taught.status.error_message();
  EXPECT_EQ(tls.Recognize(chair_).response.category(), "chair");
  Client plaintext = Connect({});
  EXPECT_EQ(plaintext.GetMemoryInfo().status.error_code(), grpc::StatusCode::UNAVAILABLE);
}

TEST_F(SecurityTest, MutualTlsRequiresAClientCertificate) {
  MakeCa();
  MakeCert("server");
  MakeCert("robot");
  daemon_->Start({"--tls-cert", Path("server.pem"), "--tls-key", Path("server.key"),
                  "--tls-client-ca", Path("ca.pem")});
  for (int i = 0; i < 1200 && daemon_->Log().find("serving") == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // up to 60 s
  }
  ASSERT_THAT(daemon_->Log(), HasSubstr("serving"));
  ASSERT_THAT(daemon_->Log(), HasSubstr("client certificates required"));
  Client without = Connect({.tls_root_ca = Read("ca.pem")});
  EXPECT_FALSE(without.GetMemoryInfo().ok());
  Client with = Connect(
      {.tls_root_ca = Read("ca.pem"), .tls_cert = Read("robot.pem"), .tls_key = Read("robot.key")});
  auto info = with.GetMemoryInfo();
  EXPECT_TRUE(info.ok()) << info.status.error_message();
}

}  // namespace
}  // namespace orthonet
