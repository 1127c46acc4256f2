// Stress: 8 concurrent clients mix Recognize, Teach, Correct (by view_id and by cloud), GetCategory
// and Forget on one daemon for a bounded time. No call may fail unexpectedly, and the final memory
// must equal what the acknowledged operations imply (each client owns its categories, so the
// expectation is exact), also after a restart.
// Duration: ORTHONET_STRESS_SECONDS (default 3; the figures in the notes come from 30).
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <map>
#include <mutex>
#include <random>
#include <thread>

#include "daemon_process.h"
#include "modelnet_clouds.h"
#include "orthonet/client/client.h"
#include "shared_data.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

TEST(Stress, EightClientsMixingEveryWriteLeaveExactlyWhatWasAcknowledged) {
  const char* env = std::getenv("ORTHONET_STRESS_SECONDS");
  const double seconds = env ? std::atof(env) : 3.0;
  const std::vector<v1::PointCloud> objects = testing::ModelNetClouds("train", 8);
  ASSERT_FALSE(objects.empty());
  const fs::path dir = testing::FreshTestDir("orthonet_stress");
  const std::string db = (dir / "memory.db").string();
  testing::DaemonProcess daemon(testing::OrthonetdPath(), db, (dir / "orthonetd.log").string());
  daemon.Start();
  ASSERT_TRUE(daemon.WaitServing()) << daemon.Log();

  constexpr int kClients = 8;
  std::mutex mu;
  std::map<std::string, std::uint64_t> expected;  // category -> views, from acknowledgements
  std::atomic<std::uint64_t> ops{0}, unexpected{0};
  std::map<std::string, std::uint64_t> op_counts;
  const auto deadline = Clock::now() + std::chrono::duration<double>(seconds);
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.emplace_back([&, i] {
      Client c(daemon.target(), ClientOptions{.client_name = "stress-" + std::to_string(i)});
      std::mt19937 rng(static_cast<unsigned>(i + 7));
      std::map<std::string, std::uint64_t> mine;  // this client's categories
      std::map<std::string, std::uint64_t> counts;
      auto fail = [&](const char* what, const grpc::Status& s) {
        ++unexpected;
        std::lock_guard lock(mu);
        ADD_FAILURE() << "client " << i << " " << what << ": " << s.error_message();
      };
      while (Clock::now() < deadline) {
        const std::string category = "s" + std::to_string(i) + "-" + std::to_string(rng() % 3);
        const v1::PointCloud& cloud = objects[rng() % objects.size()];
        const unsigned op = rng() % 10;
        if (op < 4) {
          ++counts["Recognize"];
          auto r = c.Recognize(cloud);
          if (!r.ok()) fail("Recognize", r.status);
          if (r.ok() && op == 0) {  // correct that answer by its view_id
            ++counts["Correct(view_id)"];
            auto x = c.CorrectView(r.response.view_id(), category);
            if (!x.ok())
              fail("Correct", x.status);
            else
              mine[category] = x.response.category_views();
          }
        } else if (op < 7) {
          ++counts["Teach"];
          auto r = c.Teach(category, {cloud, objects[rng() % objects.size()]});
          if (!r.ok())
            fail("Teach", r.status);
          else
            mine[category] = r.response.category_views();
        } else if (op < 8) {
          ++counts["Correct(cloud)"];
          auto r = c.CorrectCloud(cloud, category);
          if (!r.ok())
            fail("Correct", r.status);
          else
            mine[category] = r.response.category_views();
        } else if (op < 9) {
          ++counts["GetCategory"];
          auto r = c.GetCategory(category);
          const bool known = mine.count(category) > 0;
          if (known && !r.ok()) fail("GetCategory", r.status);
          if (known && r.ok() && r.response.views_size() != static_cast<int>(mine[category])) {
            ++unexpected;
            std::lock_guard lock(mu);
            ADD_FAILURE() << category << " holds " << r.response.views_size() << ", expected "
                          << mine[category];
          }
          if (!known && r.status.error_code() != grpc::StatusCode::NOT_FOUND) {
            fail("GetCategory of a forgotten category", r.status);
          }
        } else {
          ++counts["ForgetCategory"];
          auto r = c.ForgetCategory(category);
          const bool known = mine.count(category) > 0;
          if (known && !r.ok()) fail("Forget", r.status);
          if (!known && r.status.error_code() != grpc::StatusCode::NOT_FOUND)
            fail("Forget of a forgotten category", r.status);
          mine.erase(category);
        }
        ++ops;
      }
      std::lock_guard lock(mu);
      expected.insert(mine.begin(), mine.end());
      for (const auto& [k, n] : counts) op_counts[k] += n;
    });
  }
  for (auto& t : clients) t.join();

  auto held = [&](Client& c) {
    std::map<std::string, std::uint64_t> m;
    auto listed = c.ListCategories();
    EXPECT_TRUE(listed.ok()) << listed.status.error_code() << " " << listed.status.error_message();
    for (const auto& x : listed.response.categories()) m[x.name()] = x.views();
    return m;
  };
  {
    Client c(daemon.target(), ClientOptions{.client_name = "checker"});
    EXPECT_EQ(held(c), expected);
    std::uint64_t views = 0;
    for (const auto& [k, n] : expected) views += n;
    EXPECT_EQ(c.GetMemoryInfo().response.views(), views);  // RAM agrees with disk
  }
  ASSERT_EQ(daemon.Stop(), 0);
  daemon.Start();
  ASSERT_TRUE(daemon.WaitServing());
  Client after(daemon.target(), ClientOptions{.client_name = "checker"});
  EXPECT_EQ(held(after), expected);
  std::cout << "stress: " << kClients << " clients, " << seconds << " s, " << ops
            << " operations (";
  for (const auto& [k, n] : op_counts) std::cout << k << " " << n << ", ";
  std::cout << "), unexpected errors " << unexpected << ", " << expected.size()
            << " categories at the end\n";
  EXPECT_EQ(unexpected, 0u);
  daemon.Kill();
}

}  // namespace
}  // namespace orthonet
