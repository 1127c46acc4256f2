// Encoder: turns a prepared object into a fixed-length descriptor. Implementations are immutable
// after construction and safe to call from many threads at once.
#pragma once

#include <chrono>
#include <span>
#include <string>
#include <vector>

#include "orthonet/core/prepared_object.h"
#include "orthonet/core/status.h"

namespace orthonet {

using Descriptor = std::vector<float>;

class Encoder {
 public:
  virtual ~Encoder() = default;

  // Short name, e.g. "good".
  virtual std::string name() const = 0;
  // Identifies everything that changes the numbers (algorithm version, parameters, model hash).
  // Descriptors with different fingerprints are never compared.
  virtual std::string fingerprint() const = 0;
  virtual std::size_t dimension() const = 0;
  // Calibrated distance beyond which a query is "unknown" (the daemon's default unknown_distance):
  // measured on ModelNet10 as about 1.5 x the largest nearest-view distance of a test object to
  // the full training memory, so that known kinds of objects are never called unknown.
  virtual float default_unknown_distance() const = 0;

  virtual StatusOr<Descriptor> Encode(const PreparedObject& object) const = 0;

  // Several objects at once (a CNN runs them as one batch). The default calls Encode in turn.
  virtual StatusOr<std::vector<Descriptor>> EncodeBatch(
      std::span<const PreparedObject* const> objects) const;

  // As EncodeBatch, for a caller that stops waiting at `deadline`: an encoder that queues work
  // (BatchingEncoder) answers DEADLINE_EXCEEDED instead of starting it late. Others ignore it.
  using Deadline = std::chrono::steady_clock::time_point;
  virtual StatusOr<std::vector<Descriptor>> EncodeBatchBefore(
      std::span<const PreparedObject* const> objects, Deadline deadline) const;
};

}  // namespace orthonet
