#include "memory_agent.h"

#include "orthonet/core/geometry/pcd_decoder.h"

namespace orthonet {

MemoryAgent::MemoryAgent(const InstancePool& pool, const Encoder& encoder,
                         MemoryAgentSettings settings)
    : pool_(pool),
      encoder_(encoder),
      settings_(settings),
      memory_(encoder.dimension(), settings.distance, {}, FrameCount(settings.frames),
              encoder.cue_dimension()) {
  if (settings_.open_set) calibration_ = OpenSetCalibration(*settings_.open_set);
}

void MemoryAgent::Recalibrate(const std::string& category) {
  if (!calibration_) return;
  calibration_->MarkChanged(category);
  calibration_->Refresh(memory_);
}

StatusOr<PreparedObject> MemoryAgent::Prepare(std::size_t object) const {
  StatusOr<PointCloud> cloud = LoadPcdFile(pool_.entries.at(object).path);
  if (!cloud.ok()) return cloud.status();
  return PrepareObject(std::move(cloud).value(), settings_.limits, settings_.cleanup);
}

StatusOr<std::vector<Descriptor>> MemoryAgent::Store(std::span<const PreparedObject* const> objects,
                                                     std::span<const Descriptor* const> own) const {
  return EncodeForMemory(objects, settings_.frames, encoder_, own);
}

Status MemoryAgent::Reset() {
  memory_.Clear();
  if (calibration_) calibration_ = OpenSetCalibration(*settings_.open_set);
  last_object_ = SIZE_MAX;
  return Status::Ok();
}

Status MemoryAgent::Teach(const std::string& category, std::span<const std::size_t> objects) {
  std::vector<PreparedObject> prepared;
  for (std::size_t o : objects) {
    StatusOr<PreparedObject> p = Prepare(o);
    if (!p.ok()) return p.status();
    prepared.push_back(std::move(p).value());
  }
  std::vector<const PreparedObject*> batch;
  for (const PreparedObject& p : prepared) batch.push_back(&p);
  StatusOr<std::vector<Descriptor>> d = Store(batch);
  if (!d.ok()) return d.status();
  for (const Descriptor& x : *d) memory_.Add(next_view_id_++, category, x);
  Recalibrate(category);
  return Status::Ok();
}

StatusOr<std::string> MemoryAgent::Recognize(std::size_t object) {
  auto it = queries_.find(object);
  if (it == queries_.end()) {
    StatusOr<PreparedObject> p = Prepare(object);
    if (!p.ok()) return p.status();
    StatusOr<Descriptor> d = encoder_.Encode(*p);
    if (!d.ok()) return d.status();
    it = queries_.emplace(object, std::move(d).value()).first;
  }
  last_object_ = object;
  return ClassifyOpenSet(memory_, calibration_ ? &*calibration_ : nullptr, it->second, 1,
                         settings_.unknown_distance, settings_.neighbours, settings_.vote)
      .category;
}

Status MemoryAgent::Correct(const std::string& category, std::size_t object) {
  if (object != last_object_) {
    return FailedPrecondition("Correct must follow the Recognize of the same object");
  }
  if (settings_.frames == StoredFrames::kObject) {
    memory_.Add(next_view_id_++, category, queries_.at(object));
    Recalibrate(category);
    return Status::Ok();
  }
  // As the daemon does with a recent view: framed again, its Recognize's descriptor kept for its
  // own frame, and encoded under the other stored frames.
  StatusOr<PreparedObject> p = Prepare(object);
  if (!p.ok()) return p.status();
  const PreparedObject* one[] = {&*p};
  const Descriptor* own[] = {&queries_.at(object)};
  StatusOr<std::vector<Descriptor>> d = Store(one, own);
  if (!d.ok()) return d.status();
  memory_.Add(next_view_id_++, category, d->front());
  Recalibrate(category);
  return Status::Ok();
}

}  // namespace orthonet
