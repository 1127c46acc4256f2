#include "orthonet/core/encoders/batching_encoder.h"

#include <algorithm>
#include <future>

#include "orthonet/core/status_macros.h"

namespace orthonet {

struct BatchingEncoder::Job {
  std::span<const StagedObject* const> objects;
  Deadline deadline;
  std::promise<StatusOr<std::vector<Descriptor>>> result;
};

BatchingEncoder::BatchingEncoder(const Encoder& inner, BatchingOptions options)
    : inner_(inner), options_(options) {
  options_.max_batch_objects = std::max<std::size_t>(options_.max_batch_objects, 1);
  worker_ = std::thread([this] { Work(); });
}

BatchingEncoder::~BatchingEncoder() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  worker_.join();
  for (Job* job : queue_) job->result.set_value(Unavailable("the encoder is shutting down"));
}

StatusOr<Descriptor> BatchingEncoder::Encode(const PreparedObject& object) const {
  const PreparedObject* one[] = {&object};
  StatusOr<std::vector<Descriptor>> d = EncodeBatchBefore(one, Deadline::max());
  if (!d.ok()) return d.status();
  return std::move(d->front());
}

StatusOr<std::vector<Descriptor>> BatchingEncoder::EncodeBatch(
    std::span<const PreparedObject* const> objects) const {
  return EncodeBatchBefore(objects, Deadline::max());
}

StatusOr<std::vector<Descriptor>> BatchingEncoder::EncodeBatchBefore(
    std::span<const PreparedObject* const> objects, Deadline deadline) const {
  return Submit(objects, deadline, nullptr);
}

StatusOr<std::vector<Descriptor>> BatchingEncoder::Submit(
    std::span<const PreparedObject* const> objects, Deadline deadline, Arrival* arrival) const {
  {
    // Refused at once, before the work of staging (checked again when the objects join).
    std::lock_guard lock(mu_);
    if (stop_) return Unavailable("the encoder is shutting down");
    ORTHONET_RETURN_IF_ERROR(RoomLocked(objects.size()));
  }
  // The objects' own part of the work (the CNN's rendering) runs here, on the caller's thread,
  // while the encoder works on an earlier batch; the queue holds what only it can do.
  StatusOr<StagedBatch> staged = StageAll(inner_, objects);
  if (!staged.ok()) return staged.status();
  Job job{staged->objects, deadline, {}};
  std::future<StatusOr<std::vector<Descriptor>>> result = job.result.get_future();
  {
    std::lock_guard lock(mu_);
    if (arrival && arrival->queue_) {  // an Arrival of this queue (see the header)
      --expected_;
      arrival->queue_ = nullptr;
    }
    if (objects.empty()) return std::vector<Descriptor>{};
    if (stop_) return Unavailable("the encoder is shutting down");
    // A caller whose deadline passed while its views were rendered is not worth a place in the
    // queue either; counted as expired like those dropped at their turn.
    if (deadline <= std::chrono::steady_clock::now()) {
      counters_.expired += objects.size();
      return DeadlineExceeded(
          "the caller's deadline passed before its objects reached the encoder");
    }
    ORTHONET_RETURN_IF_ERROR(RoomLocked(objects.size()));
    queue_.push_back(&job);
    queued_objects_ += objects.size();
  }
  wake_.notify_one();
  return result.get();
}

BatchingEncoder::Arrival::Arrival(const BatchingEncoder* queue) : queue_(queue) {
  if (!queue_) return;
  std::lock_guard lock(queue_->mu_);
  ++queue_->expected_;
}

void BatchingEncoder::Arrival::Withdraw() {
  if (!queue_) return;
  {
    std::lock_guard lock(queue_->mu_);
    --queue_->expected_;
  }
  queue_->wake_.notify_one();
  queue_ = nullptr;
}

Status BatchingEncoder::RoomLocked(std::size_t objects) const {
  // An empty queue always admits, so one request larger than the bound still gets served.
  if (queued_objects_ == 0 || queued_objects_ + objects <= options_.max_queued_objects) {
    return Status::Ok();
  }
  counters_.rejected += objects;
  return ResourceExhausted("the encoder is busy: " + std::to_string(queued_objects_) +
                           " objects are already waiting (cnn_queue_objects = " +
                           std::to_string(options_.max_queued_objects) + "); retry with backoff");
}

Status BatchingEncoder::CheckRoom(std::size_t objects) const {
  std::lock_guard lock(mu_);
  return RoomLocked(objects);
}

BatchingCounters BatchingEncoder::counters() const {
  std::lock_guard lock(mu_);
  BatchingCounters c = counters_;
  c.queued = queued_objects_;
  return c;
}

void BatchingEncoder::Work() {
  std::unique_lock lock(mu_);
  for (;;) {
    wake_.wait(lock, [this] { return stop_ || !queue_.empty(); });
    if (stop_) return;
    // Wait (bounded) for callers that are on their way, rather than start a smaller batch and
    // make them wait a whole forward: those that announced themselves, and the clients that were
    // here when the last batch ended (those it answered are likely sending their next requests).
    // Counting those that queued meanwhile matters: with two clients taking turns, a batch of
    // one ends with the other one waiting, and waiting for the first one's next request makes
    // a batch of two (44 ms for both instead of 27 ms each here) rather than one each forever.
    if (options_.max_wait.count() > 0) {
      // From the moment the encoder is free: the first caller may already have waited a forward.
      wake_.wait_until(lock, std::chrono::steady_clock::now() + options_.max_wait, [this] {
        return stop_ || queued_objects_ >= options_.max_batch_objects ||
               (options_.adaptive_wait && expected_ == 0 && queue_.size() >= next_batch_jobs_);
      });
      if (stop_) return;
    }
    std::vector<Job*> batch;
    std::vector<Job*> expired;
    std::size_t objects = 0;
    const Deadline now = std::chrono::steady_clock::now();
    // Whole jobs in arrival order, while they fit (the first one always does).
    while (!queue_.empty()) {
      Job* job = queue_.front();
      if (job->deadline <= now) {
        expired.push_back(job);
      } else if (batch.empty() || objects + job->objects.size() <= options_.max_batch_objects) {
        batch.push_back(job);
        objects += job->objects.size();
      } else {
        break;
      }
      queue_.pop_front();
      queued_objects_ -= job->objects.size();
    }
    for (Job* job : expired) counters_.expired += job->objects.size();
    if (!batch.empty()) {
      ++counters_.batches;
      counters_.objects += objects;
      counters_.largest_batch = std::max(counters_.largest_batch, objects);
    }
    lock.unlock();
    for (Job* job : expired) {
      job->result.set_value(DeadlineExceeded(
          "the caller's deadline passed while its objects waited for the encoder"));
    }
    if (batch.empty()) {
      lock.lock();
      continue;
    }
    const auto start = std::chrono::steady_clock::now();
    std::vector<StatusOr<std::vector<Descriptor>>> results = Run(batch);
    const auto took = std::chrono::steady_clock::now() - start;
    lock.lock();
    counters_.busy_us += static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(took).count());
    // Counted before the answers go out: a caller that gets its answer and is back at once must
    // not be counted twice (a lone caller would wait for itself).
    next_batch_jobs_ = batch.size() + queue_.size();
    lock.unlock();
    for (std::size_t i = 0; i < batch.size(); ++i) {
      batch[i]->result.set_value(std::move(results[i]));
    }
    lock.lock();
  }
}

std::vector<StatusOr<std::vector<Descriptor>>> BatchingEncoder::Run(
    const std::vector<Job*>& jobs) const {
  std::vector<StatusOr<std::vector<Descriptor>>> results;
  if (jobs.size() == 1) {
    results.push_back(inner_.EncodeStaged(jobs.front()->objects));
    return results;
  }
  std::vector<const StagedObject*> all;
  for (const Job* job : jobs) all.insert(all.end(), job->objects.begin(), job->objects.end());
  StatusOr<std::vector<Descriptor>> descriptors = inner_.EncodeStaged(all);
  if (!descriptors.ok()) {
    // One caller's failure must not become everyone's: encode each job on its own.
    for (const Job* job : jobs) results.push_back(inner_.EncodeStaged(job->objects));
    return results;
  }
  auto next = std::make_move_iterator(descriptors->begin());
  for (const Job* job : jobs) {
    std::vector<Descriptor> mine(next, next + static_cast<std::ptrdiff_t>(job->objects.size()));
    next += static_cast<std::ptrdiff_t>(job->objects.size());
    results.push_back(std::move(mine));
  }
  return results;
}

Status BatchingOptions::Validate() const {
  if (max_batch_objects < 1) return InvalidArgument("cnn_batch_objects must be at least 1");
  if (max_wait.count() < 0) return InvalidArgument("cnn_batch_wait_us must be >= 0");
  return Status::Ok();
}

}  // namespace orthonet
