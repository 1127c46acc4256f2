// A full disk: the daemon runs with a file size limit (RLIMIT_FSIZE, SIGXFSZ ignored) so that
// SQLite's writes fail part-way, as on a full filesystem. Teach must fail with a status that says
// so, nothing half-written may appear, the RAM memory must stay equal to the disk, Recognize must
// keep working, and after a restart with room again exactly the acknowledged views are there.
#include <gtest/gtest.h>

#include <filesystem>

#include "daemon_process.h"
#include "modelnet_clouds.h"
#include "orthonet/client/client.h"
#include "orthonet/v1/status_code_name.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;

TEST(DiskFull, TeachFailsClearlyRecognizeKeepsWorkingAndOnlyAcknowledgedViewsSurvive) {
  const std::vector<v1::PointCloud> objects = testing::ModelNetClouds("train", 6);
  ASSERT_GE(objects.size(), 40u);
  const fs::path dir = testing::FreshTestDir("orthonet_disk_full");
  const std::string db = (dir / "memory.db").string();
  testing::DaemonProcess daemon(testing::OrthonetdPath(), db, (dir / "orthonetd.log").string());
  daemon.Start();
  ASSERT_TRUE(daemon.WaitServing()) << daemon.Log();
  {
    Client c(daemon.target());
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(c.Teach("kept", {objects[i]}).ok());
  }
  ASSERT_EQ(daemon.Stop(), 0);

  // Room for a few more views (each stores its raw cloud, ~12 kB), then the "disk" is full.
  const auto used = fs::file_size(db);
  daemon.SetFileSizeLimit(used + 64 * 1024);
  daemon.Start();
  ASSERT_TRUE(daemon.WaitServing()) << daemon.Log();
  Client c(daemon.target());
  std::vector<std::size_t> acknowledged;
  grpc::Status failure;
  std::size_t failed_object = 0;
  for (std::size_t i = 3; i < objects.size(); ++i) {
    auto r = c.Teach("more-" + std::to_string(i), {objects[i]});
    if (r.ok()) {
      acknowledged.push_back(i);
      continue;
    }
    failure = r.status;
    failed_object = i;
    break;
  }
  ASSERT_FALSE(failure.ok()) << "the file size limit never bit";
  std::cout << acknowledged.size() << " Teach calls fitted; then "
            << v1::StatusCodeName(failure.error_code()) << ": " << failure.error_message() << "\n";
  // SQLite reports a short write as "database or disk is full" (RESOURCE_EXHAUSTED) and a
  // refused one as "disk I/O error" (UNAVAILABLE: retry once there is room).
  EXPECT_TRUE(failure.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED ||
              failure.error_code() == grpc::StatusCode::UNAVAILABLE)
      << v1::StatusCodeName(failure.error_code());
  EXPECT_NE(failure.error_message().find("disk"), std::string::npos) << failure.error_message();

  // Still serving; RAM holds exactly what was acknowledged.
  auto info = c.GetMemoryInfo();
  ASSERT_TRUE(info.ok()) << info.status.error_message();
  EXPECT_EQ(info.response.views(), 3 + acknowledged.size());
  auto failed = c.Recognize(objects[failed_object]);
  ASSERT_TRUE(failed.ok()) << failed.status.error_message();
  EXPECT_NE(failed.response.category(), "more-" + std::to_string(failed_object));
  auto kept = c.Recognize(objects[0]);
  ASSERT_TRUE(kept.ok()) << kept.status.error_message();
  EXPECT_EQ(kept.response.category(), "kept");
  EXPECT_EQ(kept.response.distance(), 0.0f);
  // A second attempt fails the same clean way (no crash, no partial state).
  auto again = c.Teach("more-again", {objects[failed_object]});
  EXPECT_FALSE(again.ok());
  EXPECT_TRUE(daemon.Running());
  EXPECT_EQ(c.GetMemoryInfo().response.views(), 3 + acknowledged.size());

  // Room again: exactly the acknowledged views, each recognised as itself.
  daemon.Kill();  // as a crash would leave it
  daemon.SetFileSizeLimit(0);
  daemon.Start();
  ASSERT_TRUE(daemon.WaitServing()) << daemon.Log();
  Client after(daemon.target());
  EXPECT_EQ(after.GetMemoryInfo().response.views(), 3 + acknowledged.size());
  for (std::size_t i : acknowledged) {
    auto r = after.Recognize(objects[i]);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r.response.category(), "more-" + std::to_string(i));
    EXPECT_EQ(r.response.distance(), 0.0f);
  }
  auto categories = after.ListCategories();
  ASSERT_TRUE(categories.ok());
  for (const auto& cat : categories.response.categories()) {
    EXPECT_NE(cat.name(), "more-" + std::to_string(failed_object));
    EXPECT_NE(cat.name(), "more-again");
  }
  // And it accepts writes again.
  EXPECT_TRUE(after.Teach("after", {objects[failed_object]}).ok());
}

}  // namespace
}  // namespace orthonet
