#include "orthonet/core/status.h"

#include <string>

#include <gtest/gtest.h>

namespace orthonet {
namespace {

TEST(StatusOr, HoldsAValue) {
  const StatusOr<int> v = 7;
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(*v, 7);
  EXPECT_TRUE(v.status().ok());
}

TEST(StatusOr, HoldsAnError) {
  const StatusOr<std::string> v = NotFound("no such view");
  EXPECT_FALSE(v.ok());
  EXPECT_EQ(v.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(v.status().message(), "no such view");
}

// An OK status and no value is a bug of the caller: not ok, and its status must say so rather
// than be OK (a caller that forwards status() would report success with nothing done).
TEST(StatusOr, BuiltFromAnOkStatusIsInternal) {
  const StatusOr<int> v = Status::Ok();
  EXPECT_FALSE(v.ok());
  EXPECT_EQ(v.status().code(), StatusCode::kInternal);
  EXPECT_NE(v.status().message().find("OK status"), std::string::npos);
}

}  // namespace
}  // namespace orthonet
