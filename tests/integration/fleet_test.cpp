// A fleet on one PostgreSQL memory, through the real binaries: a real PostgreSQL 15 server this
// suite starts in a temporary folder (tests/support/postgres_server.h), three orthonetd on it,
// the real client library. What one daemon is taught, the others recognize (read-your-writes with
// min_memory_version); a retry with the same request id to another daemon stores nothing twice;
// PostgreSQL stopped: recognition goes on, writes fail with UNAVAILABLE, health says so, all
// resumes by itself; PostgreSQL and daemons killed under a teach load from three daemons lose no
// acknowledged teach; --copy-memory SQLite -> PostgreSQL -> SQLite answers identically.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "daemon_process.h"
#include "manifest.h"
#include "orthonet/client/client.h"
#include "postgres_server.h"
#include "shared_data.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

class FleetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (auto why = testing::PostgresServer::Unavailable()) GTEST_SKIP() << *why;
    dir_ = testing::FreshTestDir("orthonet_fleet");
    pg_ = std::make_unique<testing::PostgresServer>(dir_ / "pg");
    ASSERT_TRUE(pg_->Init()) << pg_->error();
    ASSERT_TRUE(pg_->Start()) << pg_->error();
    ASSERT_TRUE(pg_->CreateDatabase("fleet")) << pg_->error();
    url_ = pg_->Url("fleet");
    auto manifest = ReadManifest(testing::ModelNetPath("manifest.csv"));
    ASSERT_TRUE(manifest.ok());
    std::map<std::string, int> per_category;
    for (const auto& e : *manifest) {
      if (e.split == "train" && per_category[e.category]++ < 4) objects_.push_back(e);
    }
  }
  void TearDown() override {
    for (auto& d : daemons_) {
      if (HasFailure() && d) std::cerr << "---- log ----\n" << d->Log();
    }
    clients_.clear();
    daemons_.clear();
    pg_.reset();
  }
  // Starts one more daemon on `database`; returns its index.
  std::size_t Start(const std::string& database, const std::vector<std::string>& args = {}) {
    const std::size_t i = daemons_.size();
    daemons_.push_back(std::make_unique<testing::DaemonProcess>(
        testing::OrthonetdPath(), database, (dir_ / ("d" + std::to_string(i) + ".log")).string()));
    clients_.emplace_back();
    Restart(i, args);
    return i;
  }
  void Restart(std::size_t i, const std::vector<std::string>& args = {}) {
    daemons_[i]->Start(args);
    EXPECT_TRUE(daemons_[i]->WaitServing()) << daemons_[i]->Log();
    clients_[i] = std::make_unique<Client>(
        daemons_[i]->target(), ClientOptions{.client_name = "robot-" + std::to_string(i)});
  }
  Client& C(std::size_t i) { return *clients_[i]; }
  v1::PointCloud Pcd(std::size_t i) const {
    v1::PointCloud c;
    std::string error;
    EXPECT_TRUE(CloudFromPcdFile(objects_.at(i).path, &c, &error)) << error;
    return c;
  }
  Reply<v1::RecognizeResponse> RecognizeAt(Client& c, std::size_t object, std::uint64_t version) {
    v1::RecognizeRequest req;
    *req.mutable_cloud() = Pcd(object);
    req.set_min_memory_version(version);
    return c.Recognize(req);
  }
  template <typename Pred>
  std::optional<double> WaitFor(Pred pred, std::chrono::milliseconds timeout) {
    const auto t0 = Clock::now();
    while (Clock::now() - t0 < timeout) {
      if (pred()) return std::chrono::duration<double>(Clock::now() - t0).count();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return std::nullopt;
  }
  grpc::health::v1::HealthCheckResponse::ServingStatus Health(std::size_t i,
                                                              const std::string& service) {
    auto stub = grpc::health::v1::Health::NewStub(
        grpc::CreateChannel(daemons_[i]->target(), grpc::InsecureChannelCredentials()));
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(2));
    grpc::health::v1::HealthCheckRequest req;
    req.set_service(service);
    grpc::health::v1::HealthCheckResponse resp;
    if (!stub->Check(&ctx, req, &resp).ok()) return grpc::health::v1::HealthCheckResponse::UNKNOWN;
    return resp.status();
  }
  // Every daemon serves the same memory version, and says the store is fine.
  bool Converged(std::uint64_t* version = nullptr) {
    std::optional<std::uint64_t> seen;
    for (auto& c : clients_) {
      auto info = c->GetMemoryInfo();
      if (!info.ok() || !info.response.store_problem().empty()) return false;
      if (seen && *seen != info.response.memory_version()) return false;
      seen = info.response.memory_version();
    }
    if (version && seen) *version = *seen;
    return true;
  }

  fs::path dir_;
  std::unique_ptr<testing::PostgresServer> pg_;
  std::string url_;
  std::vector<ManifestEntry> objects_;  // 4 train objects of each of the 10 categories
  std::vector<std::unique_ptr<testing::DaemonProcess>> daemons_;
  std::vector<std::unique_ptr<Client>> clients_;
};

TEST_F(FleetTest, WhatOneDaemonIsTaughtTheOthersRecognizeAtTheVersionItReturned) {
  const std::size_t a = Start(url_), b = Start(url_), c = Start(url_);
  auto taught = C(a).Teach("mug", {Pcd(0), Pcd(1)});
  ASSERT_TRUE(taught.ok()) << taught.status.error_message();
  const std::uint64_t v1 = taught.response.memory_version();
  EXPECT_GT(v1, 0u);
  for (std::size_t other : {b, c}) {
    auto r = RecognizeAt(C(other), 0, v1);
    ASSERT_TRUE(r.ok()) << r.status.error_message();
    EXPECT_EQ(r.response.category(), "mug");
    EXPECT_EQ(r.response.distance(), 0.0f);  // the very view A stored
    EXPECT_GE(r.response.memory_version(), v1);
  }
  // Edits travel too: a rename on C, seen by A at the version C returned.
  ASSERT_TRUE(C(b).Teach("box", {Pcd(2)}).ok());
  auto renamed = C(c).RenameCategory("mug", "cup");
  ASSERT_TRUE(renamed.ok()) << renamed.status.error_message();
  auto r = RecognizeAt(C(a), 1, renamed.response.memory_version());
  ASSERT_TRUE(r.ok()) << r.status.error_message();
  EXPECT_EQ(r.response.category(), "cup");
  auto forgot = C(a).ForgetCategory("box");
  ASSERT_TRUE(forgot.ok());
  ASSERT_TRUE(RecognizeAt(C(b), 0, forgot.response.memory_version()).ok());
  auto info = C(b).GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.database_backend(), "postgresql");
  EXPECT_EQ(info.response.categories(), 1u);
  EXPECT_EQ(info.response.views(), 2u);
  EXPECT_THAT(info.response.database_path(), HasSubstr("postgresql://orthonet@127.0.0.1"));
  std::uint64_t version = 0;
  ASSERT_TRUE(WaitFor([&] { return Converged(&version); }, std::chrono::seconds(10)));
  EXPECT_EQ(version, forgot.response.memory_version());

  // A version nobody wrote yet: the answer waits, then says what this daemon serves.
  Client impatient(daemons_[c]->target(), ClientOptions{.timeout = std::chrono::seconds(2)});
  v1::RecognizeRequest ahead;
  *ahead.mutable_cloud() = Pcd(0);
  ahead.set_min_memory_version(version + 100);
  auto late = impatient.Recognize(ahead);
  EXPECT_EQ(late.status.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_THAT(late.status.error_message(),
              HasSubstr("serves memory version " + std::to_string(version)));
}

TEST_F(FleetTest, ARetryWithTheSameRequestIdToAnotherDaemonStoresNothingTwice) {
  const std::size_t a = Start(url_), b = Start(url_);
  auto first = C(a).Teach("chair", {Pcd(0), Pcd(1)}, "robot-7-teach-42");
  ASSERT_TRUE(first.ok());
  // The reply was lost on the way; the robot's retry lands on the other daemon.
  auto retry = C(b).Teach("chair", {Pcd(0), Pcd(1)}, "robot-7-teach-42");
  ASSERT_TRUE(retry.ok()) << retry.status.error_message();
  EXPECT_EQ(std::vector<std::uint64_t>(retry.response.view_ids().begin(),
                                       retry.response.view_ids().end()),
            std::vector<std::uint64_t>(first.response.view_ids().begin(),
                                       first.response.view_ids().end()));
  EXPECT_EQ(retry.response.memory_version(), first.response.memory_version());
  auto cat = C(b).GetCategory("chair");
  ASSERT_TRUE(cat.ok());
  EXPECT_EQ(cat.response.views_size(), 2);
}

TEST_F(FleetTest, PostgresStoppedRecognitionGoesOnWritesFailAndAllResumesByItself) {
  const std::size_t a = Start(url_), b = Start(url_);
  auto taught = C(a).Teach("mug", {Pcd(0)});
  ASSERT_TRUE(taught.ok());
  ASSERT_TRUE(RecognizeAt(C(b), 0, taught.response.memory_version()).ok());
  ASSERT_TRUE(pg_->Stop()) << pg_->error();

  auto r = C(b).Recognize(Pcd(0));  // from RAM
  ASSERT_TRUE(r.ok()) << r.status.error_message();
  EXPECT_EQ(r.response.category(), "mug");
  const auto t0 = Clock::now();
  auto refused = C(a).Teach("box", {Pcd(4)}, "box-1");
  std::cout << "a Teach with PostgreSQL down was refused after "
            << std::chrono::duration<double>(Clock::now() - t0).count() << " s\n";
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_THAT(refused.status.error_message(), HasSubstr("PostgreSQL at postgresql://orthonet@"));
  EXPECT_THAT(refused.status.error_message(), HasSubstr("unreachable"));
  // Health: still serving recognition, the store not.
  ASSERT_TRUE(WaitFor(
      [&] {
        return Health(b, "orthonet.v1.MemoryStore") ==
               grpc::health::v1::HealthCheckResponse::NOT_SERVING;
      },
      std::chrono::seconds(10)));
  EXPECT_EQ(Health(b, ""), grpc::health::v1::HealthCheckResponse::SERVING);
  auto info = C(b).GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_THAT(info.response.store_problem(), HasSubstr("unreachable"));

  ASSERT_TRUE(pg_->Start()) << pg_->error();
  // The robot retries with its request id until it goes through.
  Reply<v1::TeachResponse> stored;
  auto took = WaitFor(
      [&] {
        stored = C(a).Teach("box", {Pcd(4)}, "box-1");
        return stored.ok();
      },
      std::chrono::seconds(30));
  ASSERT_TRUE(took) << stored.status.error_message();
  std::cout << "writes resumed " << *took << " s after PostgreSQL was back\n";
  auto seen = RecognizeAt(C(b), 4, stored.response.memory_version());
  ASSERT_TRUE(seen.ok()) << seen.status.error_message();
  EXPECT_EQ(seen.response.category(), "box");
  ASSERT_TRUE(WaitFor([&] { return Converged(); }, std::chrono::seconds(10)));
  EXPECT_EQ(Health(b, "orthonet.v1.MemoryStore"), grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_THAT(daemons_[b]->Log(), HasSubstr("store is reachable again"));
}

// How many times (ORTHONET_FLEET_PG_RESTARTS / ORTHONET_FLEET_DAEMON_KILLS, default 3 each: CI
// size; docs/results/fleet.md ran 10 and 20).
int Rounds(const char* name) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : 3;
}

std::string Summary(std::vector<double> s) {
  if (s.empty()) return "none";
  std::sort(s.begin(), s.end());
  return "median " + std::to_string(s[s.size() / 2]) + " s, max " + std::to_string(s.back()) + " s";
}

TEST_F(FleetTest, NothingAcknowledgedIsLostWhenPostgresAndDaemonsAreKilledUnderLoad) {
  const std::size_t n = 3;
  const int pg_rounds = Rounds("ORTHONET_FLEET_PG_RESTARTS");
  const int daemon_kills = Rounds("ORTHONET_FLEET_DAEMON_KILLS");
  for (std::size_t i = 0; i < n; ++i) Start(url_);
  struct Acked {
    std::string category;
    std::vector<std::uint64_t> ids;
  };
  std::mutex mu;
  std::map<std::string, Acked> acked;  // by request id
  std::atomic<bool> stop{false};
  std::atomic<int> refused{0};
  std::atomic<Clock::rep> last_ack{0};
  std::vector<std::thread> teachers;
  for (std::size_t t = 0; t < n; ++t) {
    teachers.emplace_back([&, t] {
      for (int k = 0; !stop; ++k) {
        const std::string request = "t" + std::to_string(t) + "-" + std::to_string(k);
        const std::string category = "cat" + std::to_string((t * 7 + k) % 5);
        // Retry the same request until it is acknowledged (the daemon may be down: the client
        // then comes back to a restarted one).
        while (!stop) {
          std::unique_ptr<Client> client;
          {
            std::lock_guard lock(mu);
            client = std::make_unique<Client>(daemons_[t]->target(),
                                              ClientOptions{.timeout = std::chrono::seconds(5)});
          }
          auto r = client->Teach(category, {Pcd(static_cast<std::size_t>(k) % objects_.size())},
                                 request);
          if (r.ok()) {
            std::lock_guard lock(mu);
            acked[request] = {category,
                              {r.response.view_ids().begin(), r.response.view_ids().end()}};
            last_ack = Clock::now().time_since_epoch().count();
            break;
          }
          ++refused;
          std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
      }
    });
  }
  // Joined however the test ends (an ASSERT returns early).
  struct Join {
    std::atomic<bool>& stop;
    std::vector<std::thread>& threads;
    ~Join() {
      stop = true;
      for (auto& t : threads) {
        if (t.joinable()) t.join();
      }
    }
  } join{stop, teachers};
  auto count = [&] {
    std::lock_guard lock(mu);
    return acked.size();
  };
  // Time to recover: from PostgreSQL accepting connections again to the next acknowledged
  // teach; from a daemon's SIGKILL to its successor serving.
  std::vector<double> pg_recovery, daemon_recovery;
  for (int round = 0; round < std::max(pg_rounds, daemon_kills); ++round) {
    std::this_thread::sleep_for(std::chrono::milliseconds(700));
    if (round < pg_rounds) {
      // Every other round a crash of the database server (SIGKILL of all its processes), else
      // a clean restart.
      if (round % 2 == 0) {
        ASSERT_TRUE(pg_->Kill()) << pg_->error();
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        ASSERT_TRUE(pg_->Start()) << pg_->error();
      } else {
        ASSERT_TRUE(pg_->Restart()) << pg_->error();
      }
      const auto back = Clock::now().time_since_epoch().count();
      ASSERT_TRUE(WaitFor([&] { return last_ack.load() > back; }, std::chrono::seconds(30)));
      pg_recovery.push_back(
          std::chrono::duration<double>(Clock::duration(last_ack - back)).count());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    if (round < daemon_kills) {
      const std::size_t victim = static_cast<std::size_t>(round) % n;
      std::lock_guard lock(mu);
      const auto t0 = Clock::now();
      daemons_[victim]->Kill();
      Restart(victim);
      daemon_recovery.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    }
  }
  std::cout << pg_rounds << " PostgreSQL restarts (half of them SIGKILLs): next teach acknowledged "
            << Summary(pg_recovery) << " after it was back; " << daemon_kills
            << " daemon SIGKILLs: successor serving after " << Summary(daemon_recovery) << "\n";
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  stop = true;
  for (auto& t : teachers) t.join();
  std::cout << count() << " teaches acknowledged, " << refused.load()
            << " refused while something was down\n";
  ASSERT_GT(count(), 10u);

  ASSERT_TRUE(WaitFor([&] { return Converged(); }, std::chrono::seconds(20)));
  // Every acknowledged teach is in the memory, with the view ids it was acknowledged with.
  std::map<std::string, std::set<std::uint64_t>> stored;
  std::size_t views = 0;
  auto cats = C(0).ListCategories();
  ASSERT_TRUE(cats.ok());
  for (const auto& cat : cats.response.categories()) {
    auto got = C(0).GetCategory(cat.name());
    ASSERT_TRUE(got.ok());
    for (const auto& v : got.response.views()) {
      stored[cat.name()].insert(v.id());
      EXPECT_FALSE(v.request_id().empty());
      ++views;
    }
  }
  std::size_t lost = 0;
  for (const auto& [request, a] : acked) {
    for (std::uint64_t id : a.ids) lost += stored[a.category].count(id) == 0;
  }
  std::cout << "acknowledged views lost: " << lost << " of " << views << " stored\n";
  EXPECT_EQ(lost, 0u);
  // Nothing stored twice: each view belongs to one request id, and unacknowledged requests
  // (cut off by a kill) left at most their own one view.
  EXPECT_LE(views, count() + n);
  for (std::size_t i = 0; i < n; ++i) {
    auto info = C(i).GetMemoryInfo();
    ASSERT_TRUE(info.ok());
    EXPECT_EQ(info.response.views(), views) << "daemon " << i;
  }
}

TEST_F(FleetTest, CopyMemorySqliteToPostgresAndBackAnswersIdentically) {
  const std::string file = (dir_ / "robot.db").string(), back = (dir_ / "back.db").string();
  {
    const std::size_t d = Start(file);
    for (std::size_t i = 0; i < objects_.size(); i += 4) {
      ASSERT_TRUE(C(d).Teach(objects_[i].category, {Pcd(i), Pcd(i + 1)}).ok());
    }
    EXPECT_EQ(daemons_[d]->Stop(), 0);
  }
  for (const auto& [from, to] : {std::pair{file, url_}, std::pair{url_, back}}) {
    testing::DaemonProcess copy(testing::OrthonetdPath(), file, (dir_ / "copy.log").string());
    copy.Start({"--copy-memory", from, to});
    EXPECT_EQ(copy.WaitExit(std::chrono::seconds(120)), 0) << copy.Log();
    EXPECT_THAT(copy.Log(), HasSubstr("(identical in both)"));
  }
  // The same copy again is refused: TO must be empty.
  testing::DaemonProcess again(testing::OrthonetdPath(), file, (dir_ / "again.log").string());
  again.Start({"--copy-memory", file, url_});
  EXPECT_EQ(again.WaitExit(std::chrono::seconds(120)), 1);
  EXPECT_THAT(again.Log(), HasSubstr("holds a memory already"));

  const std::size_t original = Start(file), fleet = Start(url_), restored = Start(back);
  for (std::size_t i = 2; i < objects_.size(); i += 4) {  // objects none of them was taught
    auto want = C(original).Recognize(Pcd(i));
    ASSERT_TRUE(want.ok());
    for (std::size_t d : {fleet, restored}) {
      auto got = C(d).Recognize(Pcd(i));
      ASSERT_TRUE(got.ok());
      EXPECT_EQ(got.response.category(), want.response.category()) << objects_[i].path;
      EXPECT_EQ(got.response.distance(), want.response.distance());
      EXPECT_EQ(got.response.candidates(0).nearest_view(),
                want.response.candidates(0).nearest_view());
    }
  }
}

}  // namespace
}  // namespace orthonet
