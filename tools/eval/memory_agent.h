// MemoryAgent: the open-ended agent in process: core's encoder and InstanceMemory, doing what
// orthonetd does for each RPC (Teach encodes its views as one batch, Recognize encodes one object,
// Correct stores the last Recognize's object, under every stored frame), so that the same seed
// gives the same answers as a live daemon with the same settings.
#pragma once

#include <cstdint>
#include <optional>
#include <unordered_map>

#include "open_ended_protocol.h"
#include "orthonet/core/encoders/encoder.h"
#include "orthonet/core/geometry/object_cleanup.h"
#include "orthonet/core/geometry/stored_frames.h"
#include "orthonet/core/geometry/validation.h"
#include "orthonet/core/memory/instance_memory.h"
#include "orthonet/core/memory/open_set.h"

namespace orthonet {

struct MemoryAgentSettings {
  DistanceKind distance = DistanceKind::kChiSquared;
  float unknown_distance = 0;  // <= 0: never "unknown"
  std::size_t neighbours = 1;
  VoteRule vote = VoteRule::kMajority;
  // Frames each taught or corrected view is stored under (the daemon's stored_frames).
  StoredFrames frames = StoredFrames::kObject;
  ValidationLimits limits;
  // The daemon's cleanup and calibrated "unknown" (its defaults: SensorCleanupDefaults() and
  // OpenSetOptions{}); by default neither, as the open-ended figures were measured.
  CleanupOptions cleanup;
  std::optional<OpenSetOptions> open_set;
};

class MemoryAgent final : public OpenEndedAgent {
 public:
  MemoryAgent(const InstancePool& pool, const Encoder& encoder, MemoryAgentSettings settings);

  Status Reset() override;
  Status Teach(const std::string& category, std::span<const std::size_t> objects) override;
  StatusOr<std::string> Recognize(std::size_t object) override;
  Status Correct(const std::string& category, std::size_t object) override;

 private:
  StatusOr<PreparedObject> Prepare(std::size_t object) const;
  // The descriptors to store for `objects`, under every stored frame.
  StatusOr<std::vector<Descriptor>> Store(std::span<const PreparedObject* const> objects,
                                          std::span<const Descriptor* const> own = {}) const;

  const InstancePool& pool_;
  const Encoder& encoder_;
  MemoryAgentSettings settings_;
  InstanceMemory memory_;
  std::optional<OpenSetCalibration> calibration_;  // with settings_.open_set
  // After a Teach or Correct of `category` (as LearnedMemory does).
  void Recalibrate(const std::string& category);
  std::uint64_t next_view_id_ = 1;
  // Query descriptors are kept across experiments: an object is encoded once per run.
  std::unordered_map<std::size_t, Descriptor> queries_;
  std::size_t last_object_ = SIZE_MAX;
};

}  // namespace orthonet
