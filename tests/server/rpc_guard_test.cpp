// GuardRpc: an RPC body's answer, error or exception is counted in GetStats's figures alike.
#include "rpc/rpc_guard.h"

#include <stdexcept>

#include <gtest/gtest.h>

namespace orthonet {
namespace {

const MethodStats* Find(const std::vector<MethodStats>& all, const std::string& method) {
  for (const MethodStats& m : all) {
    if (m.method == method) return &m;
  }
  return nullptr;
}

TEST(GuardRpc, CountsAnswersAndErrors) {
  RpcStats stats;
  auto ok = [](std::string& detail) {
    detail = "stored 1 view";
    return grpc::Status::OK;
  };
  auto bad = [](std::string&) { return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "no"); };
  EXPECT_TRUE(GuardRpc("Teach", "test", stats, ok).ok());
  EXPECT_EQ(GuardRpc("Teach", "test", stats, bad).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  const std::vector<MethodStats> all = stats.Snapshot();
  const MethodStats* teach = Find(all, "Teach");
  ASSERT_NE(teach, nullptr);
  EXPECT_EQ(teach->calls, 2u);
  EXPECT_EQ(teach->errors, 1u);
  EXPECT_EQ(teach->status_codes.at("OK"), 1u);
  EXPECT_EQ(teach->status_codes.at("INVALID_ARGUMENT"), 1u);
}

TEST(GuardRpc, AnExceptionIsInternalAndCounted) {
  RpcStats stats;
  const grpc::Status thrown = GuardRpc(
      "Recognize", "test", stats,
      [](std::string&) -> grpc::Status { throw std::runtime_error("index out of range"); });
  EXPECT_EQ(thrown.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_EQ(thrown.error_message(), "internal error: index out of range");
  const grpc::Status unknown =
      GuardRpc("Recognize", "test", stats, [](std::string&) -> grpc::Status { throw 42; });
  EXPECT_EQ(unknown.error_code(), grpc::StatusCode::INTERNAL);
  const std::vector<MethodStats> all = stats.Snapshot();
  const MethodStats* recognize = Find(all, "Recognize");
  ASSERT_NE(recognize, nullptr);
  EXPECT_EQ(recognize->calls, 2u);
  EXPECT_EQ(recognize->errors, 2u);
  EXPECT_EQ(recognize->status_codes.at("INTERNAL"), 2u);
}

}  // namespace
}  // namespace orthonet
