// orthonetd's health service, served for real on a loopback port: NOT_SERVING from the first
// instant (gRPC's built-in one starts SERVING), Watch follows Set() and ends at Shutdown().
#include "rpc/health_service.h"

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

namespace orthonet {
namespace {

using grpc::health::v1::HealthCheckRequest;
using grpc::health::v1::HealthCheckResponse;

class HealthServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(&health_);
    server_ = builder.BuildAndStart();
    ASSERT_TRUE(server_);
    stub_ = grpc::health::v1::Health::NewStub(grpc::CreateChannel(
        "127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()));
  }
  void TearDown() override {
    health_.Shutdown();
    server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(1));
  }
  HealthCheckResponse::ServingStatus Check(const std::string& service, grpc::Status* status) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
    HealthCheckRequest req;
    req.set_service(service);
    HealthCheckResponse resp;
    *status = stub_->Check(&ctx, req, &resp);
    return resp.status();
  }

  HealthService health_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<grpc::health::v1::Health::Stub> stub_;
};

TEST_F(HealthServiceTest, NotServingUntilSetThenServing) {
  grpc::Status s;
  EXPECT_EQ(Check("", &s), HealthCheckResponse::NOT_SERVING);
  EXPECT_TRUE(s.ok());
  health_.Set(true);
  EXPECT_EQ(Check("", &s), HealthCheckResponse::SERVING);
  EXPECT_EQ(Check("orthonet.v1.Recognizer", &s), HealthCheckResponse::SERVING);
  Check("some.Other", &s);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
  health_.Shutdown();
  health_.Set(true);  // no way back after Shutdown
  EXPECT_EQ(Check("", &s), HealthCheckResponse::NOT_SERVING);
}

TEST_F(HealthServiceTest, WatchFollowsChangesAndEndsAtShutdown) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
  auto stream = stub_->Watch(&ctx, HealthCheckRequest());
  HealthCheckResponse resp;
  ASSERT_TRUE(stream->Read(&resp));
  EXPECT_EQ(resp.status(), HealthCheckResponse::NOT_SERVING);
  health_.Set(true);
  ASSERT_TRUE(stream->Read(&resp));
  EXPECT_EQ(resp.status(), HealthCheckResponse::SERVING);
  health_.Shutdown();
  ASSERT_TRUE(stream->Read(&resp));
  EXPECT_EQ(resp.status(), HealthCheckResponse::NOT_SERVING);
  EXPECT_FALSE(stream->Read(&resp));  // the stream ends
  EXPECT_TRUE(stream->Finish().ok());
}

TEST_F(HealthServiceTest, WatchOfAnUnknownServiceSaysSo) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
  HealthCheckRequest req;
  req.set_service("some.Other");
  auto stream = stub_->Watch(&ctx, req);
  HealthCheckResponse resp;
  ASSERT_TRUE(stream->Read(&resp));
  EXPECT_EQ(resp.status(), HealthCheckResponse::SERVICE_UNKNOWN);
  ctx.TryCancel();
}

}  // namespace
}  // namespace orthonet
