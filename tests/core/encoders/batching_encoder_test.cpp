// BatchingEncoder: the queue's rules (what joins a batch, the bound, deadlines, failure
// isolation) on an inner encoder the test can hold busy, and equality with the real MobileNet-v2
// when 8 threads share it.
#include "orthonet/core/encoders/batching_encoder.h"

#include <gtest/gtest.h>

#include <atomic>
#include <future>
#include <optional>
#include <thread>

#include "orthonet/core/encoders/cnn_encoder.h"
#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/geometry/validation.h"
#include "shared_data.h"

namespace orthonet {
namespace {

using namespace std::chrono_literals;

// An object's "descriptor" is its point count, so every answer can be traced to its object;
// an object of kPoison points fails.
class PointCountEncoder : public Encoder {
 public:
  explicit PointCountEncoder(std::string name) : name_(std::move(name)) {}
  std::string name() const override { return name_; }
  std::string fingerprint() const override { return name_ + "/v1"; }
  std::size_t dimension() const override { return 1; }
  float default_unknown_distance() const override { return 0; }
  NeighbourRule default_neighbour_rule() const override { return {5, VoteRule::kLocalMean}; }
  StatusOr<Descriptor> Encode(const PreparedObject& o) const override {
    if (o.cloud.size() == kPoison) return InvalidArgument("poisoned object");
    return Descriptor{static_cast<float>(o.cloud.size())};
  }
  static constexpr std::size_t kPoison = 999;

 private:
  std::string name_;
};

// While the gate is closed, EncodeBatch blocks, which lets a test fill the queue behind it.
class GatedEncoder final : public PointCountEncoder {
 public:
  GatedEncoder() : PointCountEncoder("gated") {}
  StatusOr<std::vector<Descriptor>> EncodeBatch(
      std::span<const PreparedObject* const> objects) const override {
    {
      std::unique_lock lock(mu_);
      batches_.push_back(objects.size());
      ++entered_;
      entered_cv_.notify_all();
      open_cv_.wait(lock, [this] { return open_; });
    }
    return Encoder::EncodeBatch(objects);
  }
  StatusOr<std::unique_ptr<StagedObject>> Stage(const PreparedObject& o) const override {
    ++staged_;
    return Encoder::Stage(o);
  }
  std::size_t staged() const { return staged_; }

  void Open() {
    std::lock_guard lock(mu_);
    open_ = true;
    open_cv_.notify_all();
  }
  void WaitEntered(std::size_t n) const {
    std::unique_lock lock(mu_);
    entered_cv_.wait(lock, [&] { return entered_ >= n; });
  }
  std::vector<std::size_t> batches() const {
    std::lock_guard lock(mu_);
    return batches_;
  }

 private:
  mutable std::mutex mu_;
  mutable std::condition_variable open_cv_, entered_cv_;
  mutable std::vector<std::size_t> batches_;
  mutable std::size_t entered_ = 0;
  mutable std::atomic<std::size_t> staged_{0};
  bool open_ = false;
};

PreparedObject ObjectWithPoints(std::size_t n) {
  PreparedObject o;
  o.cloud.points.assign(n, Eigen::Vector3f::Zero());
  return o;
}

// One caller whose batch holds the encoder (behind the closed gate) until the test opens it.
std::future<StatusOr<Descriptor>> Occupy(const BatchingEncoder& e, const GatedEncoder& inner,
                                         const PreparedObject& o) {
  auto busy = std::async(std::launch::async, [&e, &o] { return e.Encode(o); });
  inner.WaitEntered(1);
  return busy;
}

// Waits until the encoder has `n` objects queued (the callers' threads are running); fails the
// test instead of hanging if they never are.
void WaitQueued(const BatchingEncoder& e, std::size_t n) {
  const auto give_up = std::chrono::steady_clock::now() + 60s;
  while (e.counters().queued < n && std::chrono::steady_clock::now() < give_up)
    std::this_thread::sleep_for(1ms);
  EXPECT_GE(e.counters().queued, n) << "callers never queued";
}

TEST(BatchingEncoder, ALoneCallerIsEncodedAtOnceWithTheInnerEncodersAnswer) {
  GatedEncoder inner;
  inner.Open();
  BatchingEncoder e(inner, {});
  StatusOr<Descriptor> d = e.Encode(ObjectWithPoints(7));
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  EXPECT_EQ(*d, Descriptor{7});
  EXPECT_EQ(inner.batches(), std::vector<std::size_t>{1});
  EXPECT_EQ(e.fingerprint(), "gated/v1");
  // The daemon's "auto" neighbour rule comes through the queue from the encoder inside it.
  EXPECT_EQ(e.default_neighbour_rule().neighbours, 5u);
  EXPECT_EQ(e.default_neighbour_rule().vote, VoteRule::kLocalMean);
}

TEST(BatchingEncoder, CallersArrivingWhileTheEncoderIsBusyShareTheNextBatch) {
  GatedEncoder inner;
  BatchingEncoder e(inner, {.max_batch_objects = 8});
  std::vector<PreparedObject> objects;
  for (std::size_t i = 0; i < 6; ++i) objects.push_back(ObjectWithPoints(10 + i));
  std::vector<std::future<StatusOr<Descriptor>>> answers;
  answers.push_back(std::async(std::launch::async, [&] { return e.Encode(objects[0]); }));
  inner.WaitEntered(1);  // the first one is in the encoder; the next five queue behind it
  for (std::size_t i = 1; i < 6; ++i) {
    answers.push_back(std::async(std::launch::async, [&, i] { return e.Encode(objects[i]); }));
  }
  WaitQueued(e, 5);
  inner.Open();
  for (std::size_t i = 0; i < 6; ++i) {
    StatusOr<Descriptor> d = answers[i].get();
    ASSERT_TRUE(d.ok()) << d.status().ToString();
    EXPECT_EQ(*d, Descriptor{static_cast<float>(10 + i)}) << "answer " << i;
  }
  EXPECT_EQ(inner.batches(), (std::vector<std::size_t>{1, 5}));
  EXPECT_EQ(e.counters().largest_batch, 5u);
  EXPECT_EQ(e.counters().objects, 6u);
}

TEST(BatchingEncoder, BatchesNeverExceedTheLimitAndKeepRequestsWhole) {
  GatedEncoder inner;
  BatchingEncoder e(inner, {.max_batch_objects = 4});
  PreparedObject first = ObjectWithPoints(1);
  auto busy = Occupy(e, inner, first);
  // Requests of 3, 2, 2 and 1 objects: 3 fits, 3+2 does not; then 2+2; then 1.
  std::vector<std::vector<PreparedObject>> requests;
  for (std::size_t n : {3, 2, 2, 1}) {
    std::vector<PreparedObject> r;
    for (std::size_t i = 0; i < n; ++i) r.push_back(ObjectWithPoints(100 + i));
    requests.push_back(std::move(r));
  }
  std::vector<std::future<StatusOr<std::vector<Descriptor>>>> answers;
  std::size_t queued = 0;
  for (auto& r : requests) {
    answers.push_back(std::async(std::launch::async, [&e, &r] {
      std::vector<const PreparedObject*> p;
      for (const auto& o : r) p.push_back(&o);
      return e.EncodeBatch(p);
    }));
    queued += r.size();
    WaitQueued(e, queued);  // keeps the arrival order fixed
  }
  inner.Open();
  ASSERT_TRUE(busy.get().ok());
  for (std::size_t i = 0; i < answers.size(); ++i) {
    StatusOr<std::vector<Descriptor>> d = answers[i].get();
    ASSERT_TRUE(d.ok()) << d.status().ToString();
    ASSERT_EQ(d->size(), requests[i].size());
    for (std::size_t j = 0; j < d->size(); ++j) EXPECT_EQ((*d)[j], Descriptor{100.0f + j});
  }
  EXPECT_EQ(inner.batches(), (std::vector<std::size_t>{1, 3, 4, 1}));
}

TEST(BatchingEncoder, AFullQueueAnswersResourceExhaustedAtOnce) {
  GatedEncoder inner;
  BatchingEncoder e(inner, {.max_batch_objects = 8, .max_queued_objects = 2});
  PreparedObject o = ObjectWithPoints(5);
  auto busy = Occupy(e, inner, o);
  auto a = std::async(std::launch::async, [&] { return e.Encode(o); });
  auto b = std::async(std::launch::async, [&] { return e.Encode(o); });
  WaitQueued(e, 2);
  StatusOr<Descriptor> refused = e.Encode(o);  // would be the third waiting object
  EXPECT_EQ(refused.status().code(), StatusCode::kResourceExhausted);
  EXPECT_NE(refused.status().message().find("retry with backoff"), std::string::npos)
      << refused.status().message();
  EXPECT_EQ(e.counters().rejected, 1u);
  EXPECT_EQ(inner.staged(), 3u);  // the refused object was not staged (rendered) first
  inner.Open();
  EXPECT_TRUE(busy.get().ok());
  EXPECT_TRUE(a.get().ok());
  EXPECT_TRUE(b.get().ok());
  EXPECT_TRUE(e.Encode(o).ok());  // served again once the queue drained
}

TEST(BatchingEncoder, WorkWhoseDeadlinePassesBeforeItsTurnIsDroppedUnencoded) {
  GatedEncoder inner;
  BatchingEncoder e(inner, {});
  PreparedObject o = ObjectWithPoints(5);
  auto busy = Occupy(e, inner, o);
  const PreparedObject* one[] = {&o};
  // Passed while the object was staged (the CNN's rendering, slow on a loaded machine): the
  // caller hears so at once, not after the batch ahead, and takes no place in the queue.
  auto staged_late = std::async(std::launch::async, [&] {
    return e.EncodeBatchBefore(one, std::chrono::steady_clock::now() - 1ms);
  });
  ASSERT_EQ(staged_late.wait_for(10s), std::future_status::ready);
  EXPECT_EQ(staged_late.get().status().code(), StatusCode::kDeadlineExceeded);
  EXPECT_EQ(e.counters().expired, 1u);
  EXPECT_EQ(e.counters().queued, 0u);
  // Passes while the object waits in the queue: dropped when its turn comes. The deadline is
  // taken before the caller's thread starts and leaves it time to queue on a loaded machine.
  const auto deadline = std::chrono::steady_clock::now() + 500ms;
  auto queued_late =
      std::async(std::launch::async, [&] { return e.EncodeBatchBefore(one, deadline); });
  WaitQueued(e, 1);
  std::this_thread::sleep_until(deadline + 50ms);
  inner.Open();
  EXPECT_TRUE(busy.get().ok());
  EXPECT_EQ(queued_late.get().status().code(), StatusCode::kDeadlineExceeded);
  EXPECT_EQ(e.counters().expired, 2u);
  EXPECT_EQ(inner.batches(), std::vector<std::size_t>{1});  // neither late object ran
}

TEST(BatchingEncoder, OneCallersBadObjectFailsOnlyThatCaller) {
  GatedEncoder inner;
  BatchingEncoder e(inner, {});
  PreparedObject good = ObjectWithPoints(4);
  PreparedObject bad = ObjectWithPoints(GatedEncoder::kPoison);
  auto busy = Occupy(e, inner, good);
  auto a = std::async(std::launch::async, [&] { return e.Encode(good); });
  WaitQueued(e, 1);
  auto b = std::async(std::launch::async, [&] { return e.Encode(bad); });
  WaitQueued(e, 2);
  inner.Open();
  EXPECT_TRUE(busy.get().ok());
  StatusOr<Descriptor> da = a.get();
  ASSERT_TRUE(da.ok()) << da.status().ToString();
  EXPECT_EQ(*da, Descriptor{4});
  EXPECT_EQ(b.get().status().code(), StatusCode::kInvalidArgument);
}

TEST(BatchingEncoder, WaitingForCompanyGathersABatchFromCallersThatArriveApart) {
  GatedEncoder inner;
  inner.Open();
  BatchingEncoder e(inner, {.max_batch_objects = 3, .max_wait = 2s, .adaptive_wait = false});
  std::vector<PreparedObject> objects = {ObjectWithPoints(1), ObjectWithPoints(2),
                                         ObjectWithPoints(3)};
  std::vector<std::future<StatusOr<Descriptor>>> answers;
  for (std::size_t i = 0; i < 3; ++i) {
    answers.push_back(std::async(std::launch::async, [&, i] { return e.Encode(objects[i]); }));
    std::this_thread::sleep_for(50ms);  // arrive apart, well inside the 2 s wait
  }
  for (auto& a : answers) EXPECT_TRUE(a.get().ok());
  // The first caller waited (up to 2 s) until the batch was full, then all three ran together.
  EXPECT_EQ(inner.batches(), std::vector<std::size_t>{3});
}

// Two clients taking turns: while A's object is in the encoder, B's queues; when A's batch
// ends, the next one waits for A's next request (its client sends one as soon as it has its
// answer) instead of taking B alone, so the two share forwards from then on.
TEST(BatchingEncoder, TwoClientsTakingTurnsShareTheNextBatch) {
  GatedEncoder inner;
  BatchingEncoder e(inner, {.max_batch_objects = 8, .max_wait = 2s});
  const PreparedObject a1 = ObjectWithPoints(1), a2 = ObjectWithPoints(2), b = ObjectWithPoints(3);
  auto client_a = std::async(std::launch::async, [&] {
    StatusOr<Descriptor> first = e.Encode(a1);
    if (!first.ok() || *first != Descriptor{1}) return first;
    std::this_thread::sleep_for(20ms);  // the client's turn-around, well inside the 2 s wait
    return e.Encode(a2);
  });
  inner.WaitEntered(1);
  auto client_b = std::async(std::launch::async, [&] { return e.Encode(b); });
  WaitQueued(e, 1);
  inner.Open();
  StatusOr<Descriptor> da = client_a.get(), db = client_b.get();
  ASSERT_TRUE(da.ok() && db.ok());
  EXPECT_EQ(*da, Descriptor{2});
  EXPECT_EQ(*db, Descriptor{3});
  EXPECT_EQ(inner.batches(), (std::vector<std::size_t>{1, 2}));
}

// A lone caller that sends its next object the moment it has its answer is not company for
// itself: with an hour's wait, any batch that waited for it would stall this loop.
TEST(BatchingEncoder, ACallerBackAtOnceNeverWaitsForItself) {
  GatedEncoder inner;
  inner.Open();
  std::optional<BatchingEncoder> e(std::in_place, inner,
                                   BatchingOptions{.max_batch_objects = 8, .max_wait = 3600s});
  auto loop = std::async(std::launch::async, [&] {
    for (int i = 0; i < 300; ++i) {
      if (!e->Encode(ObjectWithPoints(1)).ok()) return i;
    }
    return 300;
  });
  if (loop.wait_for(60s) != std::future_status::ready) {
    e.reset();  // answers the stalled caller (UNAVAILABLE) so the test can end
    FAIL() << "a lone caller waited for company after " << loop.get() << " objects";
  }
  EXPECT_EQ(loop.get(), 300);
  EXPECT_EQ(inner.batches(), std::vector<std::size_t>(300, 1));
}

TEST(BatchingEncoder, ABatchWaitsForAnnouncedCallersButNeverForALoneOne) {
  GatedEncoder inner;
  inner.Open();
  // An hour: if a lone caller waited for company, this test would hang (and time out).
  BatchingEncoder e(inner, {.max_batch_objects = 8, .max_wait = 3600s});
  EXPECT_TRUE(e.Encode(ObjectWithPoints(1)).ok());
  {
    BatchingEncoder::Arrival withdrawn_unused(&e);  // a request that failed before encoding
  }
  EXPECT_TRUE(e.Encode(ObjectWithPoints(2)).ok());
  EXPECT_EQ(inner.batches(), (std::vector<std::size_t>{1, 1}));

  // Two requests announced; the first submits and its batch waits until the second is in.
  auto second = std::make_unique<BatchingEncoder::Arrival>(&e);
  BatchingEncoder::Arrival first(&e);
  PreparedObject a = ObjectWithPoints(3), b = ObjectWithPoints(4);
  const PreparedObject* pa[] = {&a};
  const PreparedObject* pb[] = {&b};
  const auto forever = std::chrono::steady_clock::time_point::max();
  auto fa = std::async(std::launch::async, [&] { return e.Submit(pa, forever, &first); });
  WaitQueued(e, 1);
  std::this_thread::sleep_for(30ms);  // the batch holds: the second caller is still expected
  EXPECT_EQ(inner.batches().size(), 2u);
  auto fb = std::async(std::launch::async, [&] { return e.Submit(pb, forever, second.get()); });
  EXPECT_EQ(fa.get()->front(), Descriptor{3});
  EXPECT_EQ(fb.get()->front(), Descriptor{4});
  EXPECT_EQ(inner.batches(), (std::vector<std::size_t>{1, 1, 2}));
}

// Records on which thread each part of the work ran.
class ThreadRecordingEncoder final : public PointCountEncoder {
 public:
  ThreadRecordingEncoder() : PointCountEncoder("threads") {}
  StatusOr<std::unique_ptr<StagedObject>> Stage(const PreparedObject& o) const override {
    std::lock_guard lock(mu_);
    staged_on_.push_back(std::this_thread::get_id());
    return Encoder::Stage(o);
  }
  StatusOr<std::vector<Descriptor>> EncodeStaged(
      std::span<const StagedObject* const> objects) const override {
    {
      std::lock_guard lock(mu_);
      encoded_on_.push_back(std::this_thread::get_id());
    }
    return Encoder::EncodeStaged(objects);
  }
  mutable std::mutex mu_;
  mutable std::vector<std::thread::id> staged_on_, encoded_on_;
};

TEST(BatchingEncoder, ObjectsAreStagedOnTheCallersThreadAndEncodedOnTheWorkers) {
  ThreadRecordingEncoder inner;
  BatchingEncoder e(inner, {});
  const PreparedObject a = ObjectWithPoints(5), b = ObjectWithPoints(6);
  const PreparedObject* both[] = {&a, &b};
  StatusOr<std::vector<Descriptor>> d = e.EncodeBatch(both);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  EXPECT_EQ(*d, (std::vector<Descriptor>{{5}, {6}}));
  std::lock_guard lock(inner.mu_);
  EXPECT_EQ(inner.staged_on_, (std::vector<std::thread::id>(2, std::this_thread::get_id())));
  ASSERT_EQ(inner.encoded_on_.size(), 1u);  // one batch, on the worker thread
  EXPECT_NE(inner.encoded_on_.front(), std::this_thread::get_id());
}

TEST(BatchingEncoder, EightThreadsSharingTheRealCnnGetTheirOwnDescriptors) {
  CnnOptions options;
  options.model_path = testing::SharedPath("models/mobilenetv2-12-int8-dequant-f32.onnx");
  StatusOr<std::unique_ptr<CnnEncoder>> cnn = CnnEncoder::Load(options);
  ASSERT_TRUE(cnn.ok()) << cnn.status().ToString();
  std::vector<PreparedObject> objects;
  for (const char* rel : {"chair/train/chair_0001.pcd", "bed/train/bed_0001.pcd",
                          "toilet/train/toilet_0001.pcd", "monitor/train/monitor_0001.pcd"}) {
    StatusOr<PointCloud> c = LoadPcdFile(testing::ModelNetPath(rel));
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    StatusOr<PreparedObject> o = PrepareObject(std::move(c).value(), ValidationLimits{});
    ASSERT_TRUE(o.ok()) << o.status().ToString();
    objects.push_back(std::move(o).value());
  }
  std::vector<Descriptor> alone;
  for (const PreparedObject& o : objects) alone.push_back((*cnn)->Encode(o).value());

  BatchingEncoder e(**cnn, {.max_batch_objects = 8});
  std::vector<std::future<std::vector<Descriptor>>> threads;
  for (std::size_t t = 0; t < 8; ++t) {
    threads.push_back(std::async(std::launch::async, [&, t] {
      std::vector<Descriptor> mine;
      for (std::size_t k = 0; k < 3; ++k) {
        mine.push_back(e.Encode(objects[(t + k) % objects.size()]).value());
      }
      return mine;
    }));
  }
  for (std::size_t t = 0; t < 8; ++t) {
    std::vector<Descriptor> mine = threads[t].get();
    for (std::size_t k = 0; k < 3; ++k) {
      const Descriptor& want = alone[(t + k) % objects.size()];
      ASSERT_EQ(mine[k].size(), want.size());
      double max_diff = 0, max_value = 0;
      for (std::size_t i = 0; i < want.size(); ++i) {
        max_diff = std::max(max_diff, static_cast<double>(std::abs(mine[k][i] - want[i])));
        max_value = std::max(max_value, static_cast<double>(std::abs(want[i])));
      }
      // Batched and single forwards differ only by float rounding in the convolutions.
      EXPECT_LT(max_diff, 1e-3 * max_value) << "thread " << t << " object " << k;
    }
  }
  EXPECT_EQ(e.counters().objects, 24u);
}

}  // namespace
}  // namespace orthonet
