// BatchingEncoder: shares one slow encoder (the CNN) between many concurrent callers. Callers
// queue their objects; one worker thread takes everything that is waiting (up to
// max_batch_objects) and runs it through the inner encoder as one batch, so that while one batch
// is in the network the next one gathers, and 8 clients cost close to one batched forward.
// A batch may wait (max_wait) for callers that are on their way (announced, or the clients that
// were there when the last batch ended), not for a lone caller. The queue is bounded: a caller
// who finds it full gets RESOURCE_EXHAUSTED at once, and work whose caller's deadline passed in
// the queue is dropped (DEADLINE_EXCEEDED) before it costs a forward. The same numbers come out as
// from the inner encoder alone (a batch is only a batch).
#pragma once

#include "orthonet/core/status.h"

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <thread>

#include "orthonet/core/encoders/encoder.h"
#include "orthonet/core/geometry/stored_frames.h"
#include "orthonet/core/memory/vote_rule.h"

namespace orthonet {

struct BatchingOptions {
  // Most objects in one inner EncodeBatch (a CNN object is 3 images). A single request with more
  // objects runs as one batch of its own.
  std::size_t max_batch_objects = 8;
  // How long the first waiting object may wait for others to join its batch; 0 = take only what
  // is already waiting when the encoder becomes free.
  std::chrono::microseconds max_wait{0};
  // Wait only for callers that announced themselves (Arrival) and have not submitted yet, and
  // until as many requests wait as there were callers when the last batch ended (its own and
  // those queued meanwhile), so a lone caller is not delayed; false = always wait max_wait for
  // a full batch.
  bool adaptive_wait = true;
  // Most objects waiting (not counting the batch being encoded); beyond it RESOURCE_EXHAUSTED.
  std::size_t max_queued_objects = 64;

  // OK when every field is in its range; else INVALID_ARGUMENT naming the setting (as orthonetd
  // calls it) and what it accepts.
  Status Validate() const;
};

struct BatchingCounters {
  std::uint64_t batches = 0;      // inner EncodeStaged calls (one or more forwards each)
  std::uint64_t objects = 0;      // objects encoded
  std::uint64_t rejected = 0;     // objects refused because the queue was full
  std::uint64_t expired = 0;      // dropped unencoded: deadline passed before their turn
  std::size_t largest_batch = 0;  // objects
  std::size_t queued = 0;         // objects waiting now
  // Wall time spent in the inner encoder (the CNN forwards): over a span of time, its share of
  // that span says whether the network was kept busy, and busy / objects what an object cost.
  std::uint64_t busy_us = 0;
};

class BatchingEncoder final : public Encoder {
 public:
  // `inner` must outlive this object. Starts the worker thread.
  BatchingEncoder(const Encoder& inner, BatchingOptions options);
  // Stops the worker; calls still waiting are answered UNAVAILABLE.
  ~BatchingEncoder() override;
  BatchingEncoder(const BatchingEncoder&) = delete;
  BatchingEncoder& operator=(const BatchingEncoder&) = delete;

  std::string name() const override { return inner_.name(); }
  std::string fingerprint() const override { return inner_.fingerprint(); }
  std::size_t dimension() const override { return inner_.dimension(); }
  std::size_t cue_dimension() const override { return inner_.cue_dimension(); }
  std::string network_engine() const override { return inner_.network_engine(); }
  float default_unknown_distance() const override { return inner_.default_unknown_distance(); }
  NeighbourRule default_neighbour_rule() const override { return inner_.default_neighbour_rule(); }
  StoredFrames default_stored_frames() const override { return inner_.default_stored_frames(); }

  StatusOr<Descriptor> Encode(const PreparedObject& object) const override;
  StatusOr<std::vector<Descriptor>> EncodeBatch(
      std::span<const PreparedObject* const> objects) const override;
  StatusOr<std::vector<Descriptor>> EncodeBatchBefore(
      std::span<const PreparedObject* const> objects, Deadline deadline) const override;
  Status WarmUp(std::size_t objects, std::stop_token stop) const override {
    return inner_.WarmUp(objects, std::move(stop));
  }

  // RESOURCE_EXHAUSTED (counted as rejected) if `objects` would not be admitted now, so a
  // request can be refused before the work of decoding it. Submit checks again.
  Status CheckRoom(std::size_t objects) const;

  class Arrival;
  // EncodeBatchBefore for a caller that announced itself: its Arrival (of this queue, or null)
  // is withdrawn as its objects join the queue (atomically, so a starting batch cannot miss them).
  StatusOr<std::vector<Descriptor>> Submit(std::span<const PreparedObject* const> objects,
                                           Deadline deadline, Arrival* arrival) const;

  // A caller about to submit (its request is still being decoded) announces itself, so that a
  // batch about to start waits for it (at most max_wait). Submit withdraws it; if the request
  // fails first, the destructor does. A null queue makes a no-op Arrival.
  class Arrival {
   public:
    explicit Arrival(const BatchingEncoder* queue);
    ~Arrival() { Withdraw(); }
    Arrival(const Arrival&) = delete;
    Arrival& operator=(const Arrival&) = delete;
    void Withdraw();

   private:
    friend class BatchingEncoder;
    const BatchingEncoder* queue_;
  };

  const BatchingOptions& options() const { return options_; }
  BatchingCounters counters() const;

 private:
  struct Job;
  void Work();
  Status RoomLocked(std::size_t objects) const;
  // Encodes the jobs as one inner batch (outside the lock): each job's answer, in order.
  std::vector<StatusOr<std::vector<Descriptor>>> Run(const std::vector<Job*>& jobs) const;

  const Encoder& inner_;
  BatchingOptions options_;
  mutable std::mutex mu_;
  mutable std::condition_variable wake_;
  mutable std::deque<Job*> queue_;  // jobs live on their callers' stacks
  mutable std::size_t queued_objects_ = 0;
  mutable std::size_t expected_ = 0;  // announced Arrivals not yet withdrawn
  // Callers present when the last batch ended: its own and those that queued meanwhile.
  std::size_t next_batch_jobs_ = 1;
  mutable BatchingCounters counters_;
  bool stop_ = false;
  std::thread worker_;
};

}  // namespace orthonet
