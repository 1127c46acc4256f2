// Limits and transports of orthonetd through the real binary: each limit gives a status a person
// can act on and loses nothing (message size, points per view, views per Teach, label length, an
// expired deadline never half-applies a Teach), the Unix domain socket, and grpc.health.v1 Watch.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <thread>

#include "daemon_process.h"
#include "orthonet/client/client.h"
#include "shared_data.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class LimitsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::FreshTestDir("orthonet_limits");
    daemon_ = std::make_unique<testing::DaemonProcess>(
        testing::OrthonetdPath(), (dir_ / "memory.db").string(), (dir_ / "orthonetd.log").string());
    std::string error;
    ASSERT_TRUE(
        CloudFromPcdFile(testing::ModelNetPath("chair/train/chair_0001.pcd"), &chair_, &error))
        << error;
  }
  void TearDown() override {
    if (HasFailure()) std::cerr << "---- orthonetd log ----\n" << daemon_->Log();
    daemon_.reset();
  }
  Client Start(const std::vector<std::string>& args) {
    daemon_->Start(args);
    EXPECT_TRUE(daemon_->WaitServing()) << daemon_->Log();
    return Client(daemon_->target(), ClientOptions{.client_name = "limits"});
  }
  static std::uint64_t Views(Client& c) { return c.GetMemoryInfo().response.views(); }

  fs::path dir_;
  std::unique_ptr<testing::DaemonProcess> daemon_;
  v1::PointCloud chair_;
};

TEST_F(LimitsTest, EachLimitGivesAnActionableStatusAndLosesNothing) {
  Client c = Start(
      {"--max-message-bytes", "200000", "--max-points", "5000", "--max-views-per-request", "2"});
  ASSERT_TRUE(c.Teach("chair", {chair_}).ok());

  std::vector<float> big;  // 20,000 points = 240 kB of floats: over the 200 kB message limit
  for (int i = 0; i < 20000; ++i) {
    big.insert(big.end(), {static_cast<float>(i % 100), static_cast<float>(i / 100 % 100),
                           static_cast<float>(i % 7)});
  }
  auto too_big = c.Recognize(CloudFromXyz(big));
  EXPECT_EQ(too_big.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);

  std::vector<float> many(big.begin(), big.begin() + 3 * 6000);  // 6,000 points, 72 kB
  auto too_many_points = c.Teach("grid", {CloudFromXyz(many)});
  EXPECT_EQ(too_many_points.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(too_many_points.status.error_message(), HasSubstr("5000"));

  auto too_many_views = c.Teach("chair", {chair_, chair_, chair_});
  EXPECT_EQ(too_many_views.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(too_many_views.status.error_message(), HasSubstr("at most 2"));

  auto long_label = c.Teach(std::string(65, 'x'), {chair_});
  EXPECT_EQ(long_label.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(long_label.status.error_message(), HasSubstr("64"));
  EXPECT_TRUE(c.Teach(std::string(64, 'x'), {chair_}).ok());  // the limit itself is fine

  // Still serving, nothing lost or added by the refused calls.
  EXPECT_EQ(Views(c), 2u);
  EXPECT_EQ(c.Recognize(chair_).response.category(), "chair");
}

TEST_F(LimitsTest, AnExpiredDeadlineNeverHalfAppliesATeach) {
  Client c = Start({});
  std::vector<v1::PointCloud> views(64, chair_);
  int refused = 0;
  for (int attempt = 0; attempt < 10; ++attempt) {
    Client hurried(daemon_->target(),
                   ClientOptions{.timeout = std::chrono::milliseconds(2), .client_name = "hurry"});
    auto r = hurried.Teach("rushed", views);
    if (r.status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) ++refused;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let the daemon finish
  const std::uint64_t n = Views(c);
  std::cout << refused << " of 10 Teach calls of 64 views hit their 2 ms deadline; " << n
            << " views stored\n";
  EXPECT_GT(refused, 0);
  EXPECT_EQ(n % 64, 0u) << "a Teach was applied in part";
}

TEST_F(LimitsTest, ServesOnAUnixDomainSocket) {
  const std::string socket = "unix:" + (dir_ / "orthonetd.sock").string();
  daemon_->Start({"--listen", socket});
  Client c(socket, ClientOptions{.client_name = "local"});
  ASSERT_TRUE(c.WaitForConnected(std::chrono::seconds(60))) << daemon_->Log();
  bool ready = false;
  for (int i = 0; i < 1200 && !ready; ++i) {  // up to 60 s
    ready = c.GetMemoryInfo().ok();
    if (!ready) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(ready) << daemon_->Log();
  ASSERT_TRUE(c.Teach("chair", {chair_}).ok());
  EXPECT_EQ(c.Recognize(chair_).response.category(), "chair");
}

TEST_F(LimitsTest, HealthWatchReportsServingThenNotServingOnShutdown) {
  Start({});
  auto channel = grpc::CreateChannel(daemon_->target(), grpc::InsecureChannelCredentials());
  auto stub = grpc::health::v1::Health::NewStub(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
  grpc::health::v1::HealthCheckRequest req;
  auto stream = stub->Watch(&ctx, req);
  grpc::health::v1::HealthCheckResponse resp;
  ASSERT_TRUE(stream->Read(&resp));
  EXPECT_EQ(resp.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  ::kill(daemon_->pid(), SIGTERM);
  ASSERT_TRUE(stream->Read(&resp));
  EXPECT_EQ(resp.status(), grpc::health::v1::HealthCheckResponse::NOT_SERVING);
  ctx.TryCancel();
}

}  // namespace
}  // namespace orthonet
