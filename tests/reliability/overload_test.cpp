// Backpressure: more Recognize requests than the real MobileNet-v2 can serve. The queue in front
// of the CNN is bounded: requests beyond it get RESOURCE_EXHAUSTED at once with a message that
// says to back off, work whose caller's deadline passed in the queue is dropped unencoded, the
// daemon's memory use stays bounded (peak RSS printed), and it keeps serving afterwards.
// Duration of the overload: ORTHONET_OVERLOAD_SECONDS (default 3; the note's figures: 30).
// Clients back off 50 ms after a refusal; ORTHONET_OVERLOAD_NO_BACKOFF=1 makes them hammer.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

#include "daemon_process.h"
#include "modelnet_clouds.h"
#include "orthonet/client/client.h"
#include "orthonet/v1/status_code_name.h"
#include "shared_data.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// "VmHWM" (peak resident set) or "VmRSS" of a process, in kB.
std::uint64_t ProcKb(pid_t pid, const std::string& key) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + ":", 0) == 0) return std::stoull(line.substr(key.size() + 1));
  }
  return 0;
}

class Overload : public ::testing::Test {
 protected:
  void Start(const std::vector<std::string>& extra) {
    dir_ = testing::FreshTestDir("orthonet_overload");
    daemon_ = std::make_unique<testing::DaemonProcess>(
        testing::OrthonetdPath(), (dir_ / "memory.db").string(), (dir_ / "orthonetd.log").string());
    std::vector<std::string> args = {
        "--encoder", "cnn", "--cnn-model",
        testing::SharedPath("models/mobilenetv2-12-int8-dequant-f32.onnx")};
    args.insert(args.end(), extra.begin(), extra.end());
    daemon_->Start(args);
    ASSERT_TRUE(daemon_->WaitServing()) << daemon_->Log();
    objects_ = testing::ModelNetClouds("train", 2);
    ASSERT_FALSE(objects_.empty());
    Client teacher(daemon_->target());
    ASSERT_TRUE(teacher.Teach("first", {objects_[0]}).ok());
  }

  fs::path dir_;
  std::unique_ptr<testing::DaemonProcess> daemon_;
  std::vector<v1::PointCloud> objects_;
};

TEST_F(Overload, SixtyFourClientsGetServedOrToldToBackOffAndMemoryStaysBounded) {
  const char* env = std::getenv("ORTHONET_OVERLOAD_SECONDS");
  const double seconds = env ? std::atof(env) : 3.0;
  const bool backoff = std::getenv("ORTHONET_OVERLOAD_NO_BACKOFF") == nullptr;
  Start({"--cnn-queue-objects", "16", "--cnn-batch-objects", "8"});
  const std::uint64_t rss_before = ProcKb(daemon_->pid(), "VmRSS");

  constexpr int kClients = 64;
  std::mutex mu;
  std::map<std::string, std::uint64_t> codes;
  std::string exhausted_message;
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.emplace_back([&, i] {
      Client c(daemon_->target(), ClientOptions{.timeout = std::chrono::seconds(20)});
      std::map<std::string, std::uint64_t> mine;
      std::string message;
      while (Clock::now() < end) {
        auto r = c.Recognize(objects_[static_cast<std::size_t>(i) % objects_.size()]);
        // Two kinds of RESOURCE_EXHAUSTED: the CNN queue's, and gRPC's own when all
        // max_rpc_threads are busy.
        std::string key = r.ok() ? "OK" : v1::StatusCodeName(r.status.error_code());
        if (r.status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
          const bool queue = r.status.error_message().find("encoder is busy") != std::string::npos;
          key += queue ? " (CNN queue full)" : " (" + r.status.error_message() + ")";
          if (queue) message = r.status.error_message();
        }
        ++mine[key];
        // As the message asks (without it, the storm of refusals takes the CPU from the CNN).
        if (!r.ok() && backoff) std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      std::lock_guard lock(mu);
      for (const auto& [code, n] : mine) codes[code] += n;
      if (!message.empty()) exhausted_message = message;
    });
  }
  for (auto& t : clients) t.join();
  const std::uint64_t peak = ProcKb(daemon_->pid(), "VmHWM");

  std::uint64_t total = 0;
  for (const auto& [code, n] : codes) {
    total += n;
    std::cout << "  status " << code << ": " << n << "\n";
    EXPECT_TRUE(code == "OK" || code.rfind("RESOURCE_EXHAUSTED", 0) == 0)
        << "unexpected status " << code << " x" << n;
  }
  Client c(daemon_->target());
  auto stats = c.GetStats();
  ASSERT_TRUE(stats.ok()) << stats.status.error_message();
  const auto& q = stats.response.encoder_queue();
  std::cout << kClients << " clients for " << seconds << " s: " << total << " requests, "
            << codes["OK"] << " served; CNN queue " << q.objects() << " objects in " << q.batches()
            << " batches (largest " << q.largest_batch() << "), " << q.rejected_objects()
            << " refused; daemon RSS " << rss_before / 1024 << " MiB before, peak " << peak / 1024
            << " MiB\n";
  EXPECT_GT(codes["OK"], 0u);
  const std::uint64_t queue_full = codes["RESOURCE_EXHAUSTED (CNN queue full)"];
  EXPECT_GT(queue_full, 0u);
  EXPECT_EQ(q.rejected_objects(), queue_full);
  EXPECT_NE(exhausted_message.find("retry with backoff"), std::string::npos) << exhausted_message;
  EXPECT_LE(q.largest_batch(), 8u);
  // Bounded: 16 queued objects and 8 in the network are a few MB; 64 idle request threads a few
  // more. A growth of a GiB would mean the queue is not holding.
  EXPECT_LT(peak, rss_before + 1024 * 1024) << "peak RSS " << peak << " kB";

  // Nothing was lost or changed, and the daemon serves normally afterwards.
  auto after = c.Recognize(objects_[0]);
  ASSERT_TRUE(after.ok()) << after.status.error_message();
  EXPECT_EQ(after.response.category(), "first");
  EXPECT_EQ(stats.response.views(), 1u);
}

TEST_F(Overload, WorkWhoseCallerGaveUpIsDroppedBeforeItCostsAForward) {
  // The queue is made of a few long jobs (Teach requests of 16 views: one job, one forward
  // each), so that it holds seconds of work with a handful of RPC threads busy; room for them.
  // One frame per stored view, so that a taught view is one queued object (all-signs: four).
  Start({"--cnn-batch-objects", "1", "--cnn-queue-objects", "256", "--stored-frames", "object"});
  // The warm-up's forwards (started beside start-up) would share the cores with the calls below.
  for (int i = 0; i < 600 && daemon_->Log().find("CNN networks planned") == std::string::npos;
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_NE(daemon_->Log().find("CNN networks planned"), std::string::npos) << daemon_->Log();
  Client patient(daemon_->target(), ClientOptions{.timeout = std::chrono::seconds(120)});
  // The queue's counters once `until` holds for them, or after `tries` polls `pause` apart.
  auto queue_when = [&](auto until, int tries, std::chrono::milliseconds pause) {
    v1::EncoderQueueStats q;
    for (int i = 0; i < tries; ++i) {
      auto stats = patient.GetStats();
      EXPECT_TRUE(stats.ok()) << stats.status.error_message();
      q = stats.response.encoder_queue();
      if (until(q)) break;
      std::this_thread::sleep_for(pause);
    }
    return q;
  };
  using Ms = std::chrono::duration<double, std::milli>;
  // The hurried call's deadline must outlast its way to the queue (gRPC's dispatch, parsing, the
  // frame, rendering: slow under the sanitizers, slower still beside another test; a 50 ms
  // deadline once expired before any handler saw the call) and fall well short of the wait
  // behind the queue. Both are measured here, now: three calls alone, and the encoder's time on
  // each; the slowest handling against the fastest forward.
  double handling_ms = 1, forward_ms = 1e9;
  for (int i = 0; i < 3; ++i) {
    const auto idle = queue_when([](const auto&) { return true; }, 1, {});
    const auto start = Clock::now();
    ASSERT_TRUE(patient.Recognize(objects_[1]).ok());
    const double alone_ms = Ms(Clock::now() - start).count();
    const auto after = queue_when([](const auto&) { return true; }, 1, {});
    ASSERT_EQ(after.batches(), idle.batches() + 1);
    const double forward = (after.busy_microseconds() - idle.busy_microseconds()) / 1000.0;
    forward_ms = std::min(forward_ms, forward);
    handling_ms = std::max(handling_ms, alone_ms - forward);
  }
  const auto deadline =
      std::chrono::milliseconds(static_cast<int>(std::max(10 * handling_ms, 1000.0)));
  // Waiting behind `need` objects takes at least twice that deadline.
  const auto need = static_cast<std::uint64_t>(std::ceil(2 * deadline.count() / forward_ms));
  // Enough patients (a Teach of kViews objects each) that `need` objects wait with two of them
  // to spare, at least 10 of them and all within the daemon's queue (--cnn-queue-objects 256
  // above): a faster forward needs more of them (10 were too few at 13 ms a forward).
  constexpr int kViews = 16, kQueueObjects = 256;
  const int patients = std::max(10, static_cast<int>((need + kViews - 1) / kViews) + 2);
  std::cout << "a Recognize's handling " << handling_ms << " ms, forward " << forward_ms
            << " ms: hurried deadline " << deadline.count() << " ms, sent behind >= " << need
            << " queued objects, " << patients << " patients\n";
  ASSERT_LE(patients * kViews, kQueueObjects - kViews) << "forwards too fast for this deadline";
  // Connected before it is needed: a channel's first connect counts against its call's deadline.
  Client hurried(daemon_->target(), ClientOptions{.timeout = deadline});
  ASSERT_TRUE(hurried.WaitForConnected(std::chrono::seconds(30)));
  std::vector<std::thread> busy;
  std::atomic<int> ok{0};
  const std::vector<v1::PointCloud> views(kViews, objects_[0]);
  for (int i = 0; i < patients; ++i) {
    busy.emplace_back([&] { ok += patient.Teach("first", views).ok(); });
  }
  // Should it still expire before it reaches the queue, the daemon counts nothing; so it is sent
  // again while enough still wait, up to three times, until the daemon has dropped one from its
  // queue. Every one must fail, each is dropped or never arrived, and none may cost a forward.
  int hurried_calls = 0;
  for (int attempt = 0; attempt < 3; ++attempt) {
    const auto waiting = queue_when([&](const auto& q) { return q.queued_objects() >= need; }, 3000,
                                    std::chrono::milliseconds(5));
    if (waiting.queued_objects() < need) break;
    auto late = hurried.Recognize(objects_[1]);
    ++hurried_calls;
    EXPECT_EQ(late.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
    // The daemon drops the object when its turn comes, instead of computing an answer nobody
    // waits for; its turn comes after the work ahead of it (twice its forwards allowed).
    const int polls = static_cast<int>(2 * (waiting.queued_objects() + 1) * forward_ms / 50) + 20;
    const auto q = queue_when([](const auto& q) { return q.expired_objects() > 0; }, polls,
                              std::chrono::milliseconds(50));
    if (q.expired_objects() > 0) break;
  }
  for (auto& t : busy) t.join();
  EXPECT_GE(hurried_calls, 1) << "the queue never held " << need << " objects";
  EXPECT_EQ(ok.load(), patients);
  // (Its turn may come after the last patient's answer.)
  const auto q = queue_when([](const auto& q) { return q.expired_objects() > 0; }, 100,
                            std::chrono::milliseconds(50));
  std::cout << hurried_calls << " hurried call(s), " << q.expired_objects()
            << " dropped in the queue, " << q.objects() << " objects forwarded\n";
  EXPECT_GE(q.expired_objects(), 1u) << daemon_->Log();
  EXPECT_LE(q.expired_objects(), static_cast<std::uint64_t>(hurried_calls));
  // The first Teach's, the lone calls' and the patients': no hurried one.
  EXPECT_EQ(q.objects(), 1u + 3u + static_cast<std::uint64_t>(patients * kViews));
  EXPECT_TRUE(patient.Recognize(objects_[1]).ok());
}

}  // namespace
}  // namespace orthonet
