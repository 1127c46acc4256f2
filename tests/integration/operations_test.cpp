// Operating orthonetd on a robot PC, through the real binary: two daemons sharing one database
// file see each other's edits; Backup takes a consistent copy while a client keeps teaching and
// the copy serves as a memory; systemd's notify protocol (READY, STOPPING, WATCHDOG) on a real
// notification socket; SIGTERM with clients connected (idle, or teaching).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <atomic>
#include <filesystem>
#include <map>
#include <thread>

#include "daemon_process.h"
#include "manifest.h"
#include "orthonet/client/client.h"
#include "orthonet/v1/status_code_name.h"
#include "shared_data.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

class OperationsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::FreshTestDir("orthonet_ops");
    db_ = (dir_ / "memory.db").string();
    auto manifest = ReadManifest(testing::ModelNetPath("manifest.csv"));
    ASSERT_TRUE(manifest.ok());
    for (const auto& e : *manifest) {
      if (e.split == "train" && objects_.size() < 40) objects_.push_back(e);
    }
  }
  void TearDown() override {
    for (auto& d : daemons_) {
      if (HasFailure()) std::cerr << "---- log ----\n" << d->Log();
    }
    clients_.clear();
    daemons_.clear();
  }
  // Starts one more daemon on `database`; returns its index.
  std::size_t Start(const std::string& database, const std::vector<std::string>& args = {}) {
    const std::size_t i = daemons_.size();
    daemons_.push_back(std::make_unique<testing::DaemonProcess>(
        testing::OrthonetdPath(), database, (dir_ / ("d" + std::to_string(i) + ".log")).string()));
    daemons_[i]->Start(args);
    EXPECT_TRUE(daemons_[i]->WaitServing()) << daemons_[i]->Log();
    clients_.push_back(std::make_unique<Client>(
        daemons_[i]->target(), ClientOptions{.client_name = "ops-" + std::to_string(i)}));
    return i;
  }
  v1::PointCloud Pcd(std::size_t i) const {
    v1::PointCloud c;
    std::string error;
    EXPECT_TRUE(CloudFromPcdFile(objects_.at(i).path, &c, &error)) << error;
    return c;
  }
  // Polls until pred() holds; returns the time it took, or nullopt after the timeout.
  template <typename Pred>
  std::optional<double> WaitFor(Pred pred, std::chrono::milliseconds timeout) {
    const auto t0 = Clock::now();
    while (Clock::now() - t0 < timeout) {
      if (pred()) return std::chrono::duration<double>(Clock::now() - t0).count();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return std::nullopt;
  }

  fs::path dir_;
  std::string db_;
  std::vector<ManifestEntry> objects_;
  std::vector<std::unique_ptr<testing::DaemonProcess>> daemons_;
  std::vector<std::unique_ptr<Client>> clients_;
};

TEST_F(OperationsTest, TwoDaemonsOnOneDatabaseSeeEachOthersEdits) {
  const std::size_t a = Start(db_), b = Start(db_);
  Client& perception = *clients_[a];
  Client& teaching_ui = *clients_[b];
  // Taught through B, recognized through A: exact match (distance 0) once A has reloaded.
  ASSERT_TRUE(teaching_ui.Teach("mug", {Pcd(0), Pcd(1)}).ok());
  auto seen = WaitFor(
      [&] {
        auto r = perception.Recognize(Pcd(0));
        return r.ok() && r.response.category() == "mug" && r.response.distance() == 0.0f;
      },
      std::chrono::milliseconds(60000));
  // How soon is printed, not asserted (a sanitized daemon on a loaded machine is slow): the test
  // is that the edit arrives; the poll interval bounds the delay (docs/operations.md).
  ASSERT_TRUE(seen) << "daemon A never saw B's Teach";
  std::cout << "A saw B's Teach after " << *seen << " s\n";

  // Edits through A reach B: forget, rename.
  ASSERT_TRUE(perception.Teach("box", {Pcd(2)}).ok());
  ASSERT_TRUE(perception.RenameCategory("mug", "cup").ok());
  auto renamed = WaitFor(
      [&] {
        auto r = teaching_ui.Recognize(Pcd(1));
        return r.ok() && r.response.category() == "cup";
      },
      std::chrono::milliseconds(60000));
  ASSERT_TRUE(renamed) << "daemon B never saw A's rename";
  std::cout << "B saw A's rename after " << *renamed << " s\n";
  ASSERT_TRUE(teaching_ui.ForgetCategory("cup").ok());
  auto forgotten = WaitFor(
      [&] {
        auto info = perception.GetMemoryInfo();
        return info.ok() && info.response.categories() == 1 && info.response.views() == 1;
      },
      std::chrono::milliseconds(60000));
  ASSERT_TRUE(forgotten) << "daemon A never saw B's forget";
  std::cout << "A saw B's forget after " << *forgotten << " s\n";
  EXPECT_THAT(daemons_[a]->Log(), HasSubstr("followed the change log"));
}

TEST_F(OperationsTest, BackupIsConsistentWhileAClientKeepsTeachingAndServesAsAMemory) {
  const std::size_t d = Start(db_, {"--backup-dir", dir_.string()});
  Client& client = *clients_[d];
  ASSERT_TRUE(client.Teach("first", {Pcd(0), Pcd(1), Pcd(2)}).ok());
  // A second client teaches one view after another while the backups are taken.
  std::atomic<bool> stop{false};
  std::atomic<int> taught{0};
  std::thread teacher([&] {
    Client other(daemons_[d]->target(), ClientOptions{.client_name = "teacher"});
    for (std::size_t i = 3; !stop && i < objects_.size(); ++i) {
      if (other.Teach("during", {Pcd(i)}).ok()) ++taught;
    }
  });
  std::vector<std::string> paths;
  for (int k = 0; k < 3; ++k) {
    auto b = client.Backup("copy" + std::to_string(k) + ".db");
    ASSERT_TRUE(b.ok()) << b.status.error_message();
    EXPECT_EQ(b.response.path(), (dir_ / ("copy" + std::to_string(k) + ".db")).string());
    EXPECT_GT(b.response.bytes(), 0u);
    paths.push_back(b.response.path());
  }
  stop = true;
  teacher.join();
  std::cout << taught << " views taught during the backups\n";

  // Never overwrites; refuses paths.
  EXPECT_EQ(client.Backup("copy0.db").status.error_code(), grpc::StatusCode::ALREADY_EXISTS);
  EXPECT_EQ(client.Backup("../escape.db").status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(client.Backup("/tmp/x.db").status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  auto dated = client.Backup();
  ASSERT_TRUE(dated.ok());
  EXPECT_THAT(dated.response.path(), HasSubstr("orthonet-backup-"));

  // Each copy is a whole memory of one instant: a daemon serves it, "first" is complete, and
  // the later copies hold at least as much as the earlier ones.
  std::uint64_t previous = 0;
  for (const std::string& p : paths) {
    const std::size_t r = Start(p);
    auto info = clients_[r]->GetMemoryInfo();
    ASSERT_TRUE(info.ok());
    auto listed = clients_[r]->ListCategories();
    ASSERT_TRUE(listed.ok());
    std::map<std::string, std::uint64_t> held;
    for (const auto& c : listed.response.categories()) held[c.name()] = c.views();
    EXPECT_EQ(held["first"], 3u);
    EXPECT_EQ(held["first"] + held["during"], info.response.views());
    EXPECT_GE(info.response.views(), previous);
    previous = info.response.views();
    auto rec = clients_[r]->Recognize(Pcd(1));
    ASSERT_TRUE(rec.ok());
    EXPECT_EQ(rec.response.category(), "first");
    EXPECT_EQ(rec.response.distance(), 0.0f);
  }
}

TEST_F(OperationsTest, ManyClientsShareOneMemoryAndReadEachOthersWrites) {
  const std::size_t d = Start(db_);
  const std::string target = daemons_[d]->target();
  constexpr int kWriters = 4, kPerWriter = 8;
  std::atomic<int> stale{0}, errors{0};
  std::atomic<bool> done{false};
  // Readers hammer Recognize meanwhile (the index must never be seen half-updated).
  std::vector<std::thread> readers;
  for (int r = 0; r < 2; ++r) {
    readers.emplace_back([&, r] {
      Client c(target, ClientOptions{.client_name = "reader" + std::to_string(r)});
      while (!done) {
        auto x = c.Recognize(Pcd(static_cast<std::size_t>(r)));
        if (!x.ok()) ++errors;
      }
    });
  }
  std::vector<std::thread> writers;
  for (int w = 0; w < kWriters; ++w) {
    writers.emplace_back([&, w] {
      Client teacher(target, ClientOptions{.client_name = "writer" + std::to_string(w)});
      Client observer(target, ClientOptions{.client_name = "observer" + std::to_string(w)});
      for (int k = 0; k < kPerWriter; ++k) {
        const std::size_t object = static_cast<std::size_t>(w * kPerWriter + k);
        const std::string label = "w" + std::to_string(w) + "-" + std::to_string(k);
        if (!teacher.Teach(label, {Pcd(object)}).ok()) {
          ++errors;
          continue;
        }
        // The very next Recognize, by another client, already uses the acknowledged view.
        auto seen = observer.Recognize(Pcd(object));
        if (!seen.ok() || seen.response.distance() != 0.0f) ++stale;
      }
    });
  }
  for (auto& t : writers) t.join();
  done = true;
  for (auto& t : readers) t.join();
  EXPECT_EQ(errors, 0);
  EXPECT_EQ(stale, 0);
  auto info = clients_[d]->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.views(), static_cast<std::uint64_t>(kWriters * kPerWriter));
  EXPECT_EQ(info.response.categories(), static_cast<std::uint64_t>(kWriters * kPerWriter));
  // And the disk agrees with RAM after a restart.
  clients_.clear();
  ASSERT_EQ(daemons_[d]->Stop(), 0);
  Start(db_);
  EXPECT_EQ(clients_.back()->GetMemoryInfo().response.views(), info.response.views());
}

TEST_F(OperationsTest, StatsCountCallsStatusCodesAndLatencyPerRpc) {
  const std::size_t d = Start(db_);
  Client& c = *clients_[d];
  ASSERT_TRUE(c.Teach("mug", {Pcd(0)}).ok());
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(c.Recognize(Pcd(1)).ok());
  EXPECT_FALSE(c.Recognize(v1::PointCloud()).ok());  // INVALID_ARGUMENT
  EXPECT_FALSE(c.ForgetCategory("nothing").ok());    // NOT_FOUND
  auto stats = c.GetStats();
  ASSERT_TRUE(stats.ok()) << stats.status.error_message();
  std::map<std::string, v1::MethodStats> by;
  for (const auto& m : stats.response.methods()) by[m.method()] = m;
  ASSERT_TRUE(by.count("Recognize"));
  const v1::MethodStats& r = by["Recognize"];
  EXPECT_EQ(r.calls(), 21u);
  EXPECT_EQ(r.errors(), 1u);
  EXPECT_EQ(r.status_codes().at("OK"), 20u);
  EXPECT_EQ(r.status_codes().at("INVALID_ARGUMENT"), 1u);
  EXPECT_GT(r.latency_ms_p50(), 0.0);
  EXPECT_LE(r.latency_ms_p50(), r.latency_ms_p99());
  EXPECT_LE(r.latency_ms_p99(), r.latency_ms_max());
  EXPECT_EQ(by["Teach"].calls(), 1u);
  EXPECT_EQ(by["ForgetCategory"].status_codes().at("NOT_FOUND"), 1u);
  EXPECT_EQ(stats.response.views(), 1u);
  EXPECT_GT(stats.response.uptime_seconds(), 0.0);
  std::cout << "Recognize p50 " << r.latency_ms_p50() << " ms, p99 " << r.latency_ms_p99()
            << " ms, max " << r.latency_ms_max() << " ms\n";
}

// A datagram socket standing in for systemd's notification socket.
class NotifySocket {
 public:
  explicit NotifySocket(const std::string& path) : path_(path) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
    ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
    timeval tv{0, 100000};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }
  ~NotifySocket() {
    ::close(fd_);
    ::unlink(path_.c_str());
  }
  // Every message received until `what` appears in one, or the timeout.
  std::string ReadUntil(const std::string& what, std::chrono::milliseconds timeout) {
    const auto t0 = Clock::now();
    while (Clock::now() - t0 < timeout) {
      char buf[4096];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n > 0) {
        received_ += std::string(buf, static_cast<std::size_t>(n)) + "\n";
        if (received_.find(what) != std::string::npos) break;
      }
    }
    return received_;
  }

 private:
  std::string path_;
  int fd_;
  std::string received_;
};

TEST_F(OperationsTest, TellsSystemdReadyWatchdogAndStopping) {
  const std::string socket_path = (dir_ / "notify.sock").string();
  NotifySocket notify(socket_path);
  ::setenv("NOTIFY_SOCKET", socket_path.c_str(), 1);
  ::setenv("WATCHDOG_USEC", "200000", 1);  // 0.2 s: pings every 0.1 s
  const std::size_t d = Start(db_);
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
  std::string got = notify.ReadUntil("READY=1", std::chrono::seconds(5));
  EXPECT_THAT(got, HasSubstr("READY=1"));
  EXPECT_THAT(got, HasSubstr("STATUS=serving 0 views"));
  got = notify.ReadUntil("WATCHDOG=1", std::chrono::seconds(3));
  EXPECT_THAT(got, HasSubstr("WATCHDOG=1"));
  clients_.clear();
  ::kill(daemons_[d]->pid(), SIGTERM);
  got = notify.ReadUntil("STOPPING=1", std::chrono::seconds(5));
  EXPECT_THAT(got, HasSubstr("STOPPING=1"));
  EXPECT_EQ(daemons_[d]->WaitExit(), 0);
}

// Robots keep their channel open between calls. gRPC's Shutdown waits its whole deadline for
// such connections, so a restart used to cost the full grace period; the daemon now closes them
// as soon as its own calls are done. With a 60 s grace, only that makes it exit within 30 s.
TEST_F(OperationsTest, SigtermWithAnIdleClientConnectedDoesNotWaitForIt) {
  const std::size_t d = Start(db_, {"--shutdown-grace-ms", "60000"});
  ASSERT_TRUE(clients_[d]->Teach("mug", {Pcd(0)}).ok());  // connected, and now idle
  const auto t0 = Clock::now();
  ::kill(daemons_[d]->pid(), SIGTERM);
  EXPECT_EQ(daemons_[d]->WaitExit(std::chrono::seconds(30)), 0)
      << "orthonetd waited for a client that had nothing in flight";
  std::cout << "stopped " << std::chrono::duration<double>(Clock::now() - t0).count()
            << " s after SIGTERM with an idle client connected\n";
  EXPECT_THAT(daemons_[d]->Log(), HasSubstr("calls in progress finished after"));
  // The client still holds its channel; the daemon is back on the same file with the view.
  daemons_[d]->Start();
  ASSERT_TRUE(daemons_[d]->WaitServing());
  Client again(daemons_[d]->target());
  auto r = again.Recognize(Pcd(0));
  ASSERT_TRUE(r.ok()) << r.status.error_message();
  EXPECT_EQ(r.response.category(), "mug");
}

// SIGTERM while clients teach: the calls already running finish (their OK is on disk after the
// restart); later ones get UNAVAILABLE from the daemon, or CANCELLED from gRPC when they were
// still in transit as it closed — neither stored anything, and a retry with the same request_id
// after the restart stores the view exactly once. The exit is clean.
TEST_F(OperationsTest, SigtermLetsRunningTeachesFinishAndRefusesLaterOnes) {
  const std::size_t d = Start(db_);
  constexpr int kClients = 4;
  struct Teacher {
    std::size_t acked = 0;
    std::string refusal, failed_request_id;
    std::size_t failed_object = 0;
  };
  std::vector<Teacher> teachers(kClients);
  std::atomic<int> acked{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kClients; ++t) {
    threads.emplace_back([&, t] {
      Client c(daemons_[d]->target(), ClientOptions{.client_name = "teacher"});
      for (int i = 0;; ++i) {
        const std::size_t object = (t * 7 + i) % objects_.size();
        const std::string id = "t" + std::to_string(t) + "-" + std::to_string(i);
        auto r = c.Teach("obj" + std::to_string(t), {Pcd(object)}, id);
        if (!r.ok()) {  // the daemon is going away: this teacher stops
          teachers[t].refusal = std::string(v1::StatusCodeName(r.status.error_code())) + ": " +
                                r.status.error_message();
          teachers[t].failed_request_id = id;
          teachers[t].failed_object = object;
          return;
        }
        teachers[t].acked += r.response.view_ids_size();
        ++acked;
      }
    });
  }
  const bool teaching =
      WaitFor([&] { return acked.load() >= 40; }, std::chrono::milliseconds(60000)).has_value();
  ::kill(daemons_[d]->pid(), SIGTERM);  // also ends the teachers if they never got going
  EXPECT_EQ(daemons_[d]->WaitExit(std::chrono::seconds(30)), 0);
  for (auto& th : threads) th.join();
  ASSERT_TRUE(teaching) << "fewer than 40 Teaches acknowledged in 60 s";
  const std::string log = daemons_[d]->Log();
  const std::size_t at = log.find("received SIGTERM");
  const std::size_t done = log.find("calls in progress finished after");
  ASSERT_NE(at, std::string::npos);
  ASSERT_NE(done, std::string::npos) << "the running calls did not finish within the grace";
  std::cout << log.substr(done, log.find('\n', done) - done) << "\n";
  for (int t = 0; t < kClients; ++t) {
    std::cout << "teacher " << t << ": " << teachers[t].acked << " acknowledged, stopped on "
              << teachers[t].refusal << "\n";
    EXPECT_THAT(teachers[t].refusal, ::testing::AnyOf(::testing::StartsWith("UNAVAILABLE"),
                                                      ::testing::StartsWith("CANCELLED")));
  }

  daemons_[d]->Start();
  ASSERT_TRUE(daemons_[d]->WaitServing()) << daemons_[d]->Log();
  Client after(daemons_[d]->target());
  auto views_of = [&](int t) {
    auto cat = after.GetCategory("obj" + std::to_string(t));
    return cat.ok() ? std::size_t{cat.response.category().views()} : std::size_t{0};
  };
  std::size_t total = 0;
  for (int t = 0; t < kClients; ++t) {
    EXPECT_EQ(views_of(t), teachers[t].acked) << "teacher " << t;
    total += teachers[t].acked;
  }
  std::cout << total << " acknowledged views, all on disk after the restart, nothing more\n";
  for (int t = 0; t < kClients; ++t) {
    for (int attempt = 0; attempt < 2; ++attempt) {  // the second one is answered from the first
      auto r = after.Teach("obj" + std::to_string(t), {Pcd(teachers[t].failed_object)},
                           teachers[t].failed_request_id);
      ASSERT_TRUE(r.ok()) << r.status.error_message();
    }
    EXPECT_EQ(views_of(t), teachers[t].acked + 1) << "teacher " << t;
  }
}

}  // namespace
}  // namespace orthonet
