// Encoder: turns a prepared object into a fixed-length descriptor. Implementations are immutable
// after construction and safe to call from many threads at once.
#pragma once

#include <chrono>
#include <memory>
#include <span>
#include <stop_token>
#include <string>
#include <vector>

#include "orthonet/core/encoders/descriptor.h"
#include "orthonet/core/geometry/prepared_object.h"
#include "orthonet/core/status.h"

namespace orthonet {

// The memory's policies that an encoder has defaults for (geometry/stored_frames.h,
// memory/vote_rule.h): declared only, so that an encoder's users do not compile the memory's.
enum class StoredFrames;
struct NeighbourRule;

// An object with the part of its encoding done that needs nothing shared (a CNN's three view
// images), made by Encoder::Stage and only meaningful to the encoder that made it.
class StagedObject {
 public:
  virtual ~StagedObject() = default;
};

class Encoder {
 public:
  virtual ~Encoder() = default;

  // Short name, e.g. "good".
  virtual std::string name() const = 0;
  // Identifies everything that changes the numbers (algorithm version, parameters, model hash).
  // Descriptors with different fingerprints are never compared.
  virtual std::string fingerprint() const = 0;
  virtual std::size_t dimension() const = 0;
  // What runs the encoder's network ("opencv", "torch", ...); empty for encoders without one.
  virtual std::string network_engine() const { return {}; }
  // The last values of the descriptor that are an optional cue (colour: all zero when the object
  // had none), compared only where both sides have one (InstanceMemory). Default: none.
  virtual std::size_t cue_dimension() const { return 0; }
  // What the encoder runs with when a setting is "auto" (the daemon's unknown_distance,
  // neighbours and vote_rule, stored_frames): each encoder returns its entry of
  // encoder_defaults.h, the one place those values live.
  virtual float default_unknown_distance() const = 0;
  virtual NeighbourRule default_neighbour_rule() const = 0;
  virtual StoredFrames default_stored_frames() const;  // kObject unless overridden

  virtual StatusOr<Descriptor> Encode(const PreparedObject& object) const = 0;

  // Several objects at once (a CNN runs them as one batch). The default calls Encode in turn.
  virtual StatusOr<std::vector<Descriptor>> EncodeBatch(
      std::span<const PreparedObject* const> objects) const;

  // As EncodeBatch, for a caller that stops waiting at `deadline`: an encoder that queues work
  // (BatchingEncoder) answers DEADLINE_EXCEEDED instead of starting it late. Others ignore it.
  using Deadline = std::chrono::steady_clock::time_point;
  virtual StatusOr<std::vector<Descriptor>> EncodeBatchBefore(
      std::span<const PreparedObject* const> objects, Deadline deadline) const;

  // Encoding in two parts, for an encoder shared through a queue (BatchingEncoder): Stage does
  // one object's own work on the caller's thread, while the shared part runs someone else's
  // batch; EncodeStaged does the shared part for many staged objects at once. EncodeBatch gives
  // the same numbers. The defaults stage nothing (the staged object points at `object`, which
  // must outlive it) and EncodeStaged calls EncodeBatch.
  virtual StatusOr<std::unique_ptr<StagedObject>> Stage(const PreparedObject& object) const;
  virtual StatusOr<std::vector<Descriptor>> EncodeStaged(
      std::span<const StagedObject* const> objects) const;

  // Gets ready for batches of up to `objects` objects, so that the first requests do not pay
  // for it (the CNN builds and runs its network at each batch size it will use). Default: none.
  // Once `stop` is requested it returns CANCELLED before the next step (a daemon stopped while
  // it plans does not finish planning for requests that will never come).
  virtual Status WarmUp(std::size_t objects, std::stop_token stop) const;
};

// Objects staged by one encoder (owned), with the pointers its EncodeStaged takes, in order.
struct StagedBatch {
  std::vector<std::unique_ptr<StagedObject>> owned;
  std::vector<const StagedObject*> objects;
};
StatusOr<StagedBatch> StageAll(const Encoder& encoder,
                               std::span<const PreparedObject* const> objects);

// EncodeBatch and Encode for an encoder whose work is Stage then EncodeStaged (the CNN, the
// colour cue): the batch staged and encoded at once, and one object as a batch of one.
StatusOr<std::vector<Descriptor>> EncodeByStaging(const Encoder& encoder,
                                                  std::span<const PreparedObject* const> objects);
StatusOr<Descriptor> EncodeOneByStaging(const Encoder& encoder, const PreparedObject& object);

}  // namespace orthonet
