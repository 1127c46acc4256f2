// Crash campaign: nothing acknowledged is ever lost, on both backends (an SQLite file; a database
// on a real PostgreSQL server this suite starts). Each trial starts orthonetd on a fresh
// database, lets 4 clients teach and correct concurrently (every request with a unique
// request_id), SIGKILLs the daemon at a random moment after the first acknowledgement, checks the
// store (SQLite: PRAGMA integrity_check; PostgreSQL: no view without its category, the change log
// gapless), restarts the daemon and checks that
//   - every acknowledged Teach/Correct is present, exactly once, under its category;
//   - every request that reached the disk is there whole (no request half-present);
//   - replaying an acknowledged request_id stores nothing and gives the first answer;
//   - every stored cloud is recognized as its category at distance 0 (answers = the log's replay).
// Trials: ORTHONET_CRASH_TRIALS (default 5, CI-sized); the full campaign is
//   ORTHONET_CRASH_TRIALS=50 build/tests/reliability/orthonet_reliability_tests
//   --gtest_filter='*/CrashCampaign.*'
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <atomic>
#include <filesystem>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include "daemon_process.h"
#include "modelnet_clouds.h"
#include "orthonet/client/client.h"
#include "postgres_server.h"
#include "shared_data.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;

struct Attempt {
  std::string request_id, category;
  std::size_t views = 0;
  std::vector<std::size_t> objects;  // indices into the object list
  bool acknowledged = false;
  std::vector<std::uint64_t> view_ids;  // from the acknowledgement
  bool is_correct = false;
};

std::string IntegrityCheck(const std::string& path) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    sqlite3_close(db);
    return "cannot open";
  }
  std::string result;
  sqlite3_exec(
      db, "PRAGMA integrity_check",
      [](void* out, int, char** values, char**) {
        *static_cast<std::string*>(out) += values[0] ? values[0] : "";
        return 0;
      },
      &result, nullptr);
  sqlite3_close(db);
  return result;
}

// What PostgreSQL guarantees itself (its WAL) is not checked again; orthonet's own invariants are.
std::string PostgresConsistency(const testing::PostgresServer& server, const std::string& db) {
  const auto orphans =
      server.Query(db,
                   "SELECT count(*) FROM views v LEFT JOIN categories c ON c.id = v.category_id "
                   "WHERE c.id IS NULL");
  const auto gaps = server.Query(db, "SELECT coalesce(max(seq), 0) - count(*) FROM changes");
  if (orphans != "0" || gaps != "0") {
    return "views without a category: " + orphans.value_or("?") +
           ", missing changes: " + gaps.value_or("?");
  }
  return "ok";
}

class CrashCampaign : public ::testing::TestWithParam<std::string> {};

TEST_P(CrashCampaign, NothingAcknowledgedIsLostAndNothingIsHalfPresent) {
  const char* env = std::getenv("ORTHONET_CRASH_TRIALS");
  const int trials = env ? std::atoi(env) : 5;
  const bool postgres = GetParam() == "postgresql";
  std::unique_ptr<testing::PostgresServer> server;
  const fs::path server_dir = testing::FreshTestDir("orthonet_crash_pg");
  if (postgres) {
    if (auto why = testing::PostgresServer::Unavailable()) GTEST_SKIP() << *why;
    server = std::make_unique<testing::PostgresServer>(server_dir);
    ASSERT_TRUE(server->Init() && server->Start()) << server->error();
  }
  const std::vector<v1::PointCloud> objects = testing::ModelNetClouds("train", 16);
  ASSERT_FALSE(objects.empty());
  constexpr int kClients = 4;
  std::mt19937 rng(20261213);
  std::size_t total_acked = 0, total_attempts = 0, total_views = 0, lost = 0, partial = 0;

  for (int trial = 0; trial < trials; ++trial) {
    const fs::path dir = testing::FreshTestDir("orthonet_crash_" + std::to_string(trial));
    const std::string name = "trial" + std::to_string(trial);
    if (postgres) ASSERT_TRUE(server->CreateDatabase(name)) << server->error();
    const std::string db = postgres ? server->Url(name) : (dir / "memory.db").string();
    testing::DaemonProcess daemon(testing::OrthonetdPath(), db, (dir / "orthonetd.log").string());
    daemon.Start();
    ASSERT_TRUE(daemon.WaitServing()) << daemon.Log();

    std::mutex mu;
    std::vector<Attempt> attempts;
    std::atomic<bool> stop{false};
    std::atomic<std::size_t> acknowledged{0};
    std::atomic<int> running{kClients};
    std::vector<std::thread> clients;
    for (int c = 0; c < kClients; ++c) {
      clients.emplace_back([&, c] {
        Client client(daemon.target(), ClientOptions{.timeout = std::chrono::seconds(30),
                                                     .client_name = "crash-" + std::to_string(c)});
        std::mt19937 local(static_cast<unsigned>(trial * 100 + c));
        // Each client owns the objects i with i % kClients == c, so a cloud has one category.
        std::vector<std::size_t> mine;
        for (std::size_t i = static_cast<std::size_t>(c); i < objects.size(); i += kClients)
          mine.push_back(i);
        for (int k = 0; !stop; ++k) {
          Attempt a;
          a.request_id =
              "t" + std::to_string(trial) + "-c" + std::to_string(c) + "-" + std::to_string(k);
          a.category = "cat" + std::to_string(c);
          a.is_correct = local() % 4 == 0;
          a.views = a.is_correct ? 1 : 1 + local() % 3;
          std::vector<v1::PointCloud> views;
          for (std::size_t v = 0; v < a.views; ++v) {
            a.objects.push_back(mine[local() % mine.size()]);
            views.push_back(objects[a.objects.back()]);
          }
          grpc::Status status;
          std::vector<std::uint64_t> ids;
          if (a.is_correct) {
            auto r = client.CorrectCloud(views[0], a.category, a.request_id);
            status = r.status;
            ids.assign(r.response.view_ids().begin(), r.response.view_ids().end());
          } else {
            auto r = client.Teach(a.category, views, a.request_id);
            status = r.status;
            ids.assign(r.response.view_ids().begin(), r.response.view_ids().end());
          }
          a.acknowledged = status.ok();
          a.view_ids = ids;
          if (a.acknowledged) ++acknowledged;
          {
            std::lock_guard lock(mu);
            attempts.push_back(a);
          }
          if (!status.ok()) break;  // the daemon is gone
        }
        --running;
      });
    }
    // The random moment counts from the first acknowledgement, not from the start: a slow
    // machine (or the sanitizers) may not finish one Teach in the first half second, and a
    // trial that kills before any acknowledgement checks nothing.
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (acknowledged == 0 && running > 0 && std::chrono::steady_clock::now() < give_up)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const bool progressed = acknowledged > 0;
    if (progressed) std::this_thread::sleep_for(std::chrono::milliseconds(rng() % 400));
    const int killed = daemon.Kill();
    stop = true;
    for (auto& t : clients) t.join();
    ASSERT_TRUE(progressed) << "trial " << trial << ": nothing acknowledged before the kill\n"
                            << daemon.Log();
    ASSERT_EQ(killed, -SIGKILL);

    ASSERT_EQ(postgres ? PostgresConsistency(*server, name) : IntegrityCheck(db), "ok")
        << "trial " << trial;

    daemon.Start();
    ASSERT_TRUE(daemon.WaitServing()) << daemon.Log();
    Client check(daemon.target(), ClientOptions{.client_name = "checker"});
    // What is on disk, per request id.
    std::map<std::string, std::vector<std::uint64_t>> stored;  // request_id -> view ids
    std::map<std::uint64_t, std::string> category_of;
    auto listed = check.ListCategories();
    ASSERT_TRUE(listed.ok());
    for (const auto& cat : listed.response.categories()) {
      auto shown = check.GetCategory(cat.name());
      ASSERT_TRUE(shown.ok());
      for (const auto& v : shown.response.views()) {
        stored[v.request_id()].push_back(v.id());
        category_of[v.id()] = cat.name();
      }
    }
    std::size_t acked = 0;
    for (const Attempt& a : attempts) {
      ++total_attempts;
      auto it = stored.find(a.request_id);
      const std::size_t present = it == stored.end() ? 0 : it->second.size();
      if (a.acknowledged) {
        ++acked;
        total_views += a.views;
        if (present != a.views) ++lost;
        EXPECT_EQ(present, a.views) << "acknowledged " << a.request_id << " has " << present
                                    << " of its " << a.views << " views after the crash";
        for (std::uint64_t id : a.view_ids) EXPECT_EQ(category_of[id], a.category) << id;
      } else if (present != 0 && present != a.views) {
        ++partial;
        ADD_FAILURE() << "unacknowledged " << a.request_id << " is half-present: " << present
                      << " of " << a.views;
      }
    }
    // Nothing on disk that nobody sent.
    std::set<std::string> sent;
    for (const Attempt& a : attempts) sent.insert(a.request_id);
    for (const auto& [id, views] : stored) EXPECT_TRUE(sent.count(id)) << "unknown request " << id;
    // Replaying acknowledged requests stores nothing and answers as the first time.
    const auto before = check.GetMemoryInfo().response.views();
    for (const Attempt& a : attempts) {
      if (!a.acknowledged) continue;
      std::vector<v1::PointCloud> views;
      for (std::size_t o : a.objects) views.push_back(objects[o]);
      auto again = a.is_correct ? check.CorrectCloud(views[0], a.category, a.request_id).status
                                : check.Teach(a.category, views, a.request_id).status;
      EXPECT_TRUE(again.ok()) << a.request_id << ": " << again.error_message();
    }
    EXPECT_EQ(check.GetMemoryInfo().response.views(), before);
    // Every stored cloud is recognized exactly as its category.
    for (const Attempt& a : attempts) {
      if (!a.acknowledged) continue;
      auto r = check.Recognize(objects[a.objects[0]]);
      ASSERT_TRUE(r.ok());
      EXPECT_EQ(r.response.category(), a.category);
      EXPECT_EQ(r.response.distance(), 0.0f);
    }
    total_acked += acked;
    daemon.Kill();
    if (!HasFailure()) fs::remove_all(dir);
  }
  server.reset();
  std::cout << "crash campaign (" << GetParam() << "): " << trials << " trials, " << total_attempts
            << " requests sent, " << total_acked << " acknowledged (" << total_views
            << " views), lost " << lost << ", half-present " << partial << "\n";
  EXPECT_GT(total_acked, 0u);
}

INSTANTIATE_TEST_SUITE_P(Backends, CrashCampaign, ::testing::Values("sqlite", "postgresql"),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

}  // namespace
}  // namespace orthonet
