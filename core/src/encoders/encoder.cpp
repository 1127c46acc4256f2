#include "orthonet/core/encoders/encoder.h"

#include "orthonet/core/geometry/stored_frames.h"

namespace orthonet {

StoredFrames Encoder::default_stored_frames() const { return StoredFrames::kObject; }

namespace {

// The default Stage: nothing done yet, only where the object is.
struct UnstagedObject final : StagedObject {
  explicit UnstagedObject(const PreparedObject& o) : object(&o) {}
  const PreparedObject* object;
};

}  // namespace

StatusOr<std::vector<Descriptor>> Encoder::EncodeBatch(
    std::span<const PreparedObject* const> objects) const {
  std::vector<Descriptor> out;
  out.reserve(objects.size());
  for (const PreparedObject* object : objects) {
    StatusOr<Descriptor> d = Encode(*object);
    if (!d.ok()) return d.status();
    out.push_back(std::move(d).value());
  }
  return out;
}

StatusOr<std::vector<Descriptor>> Encoder::EncodeBatchBefore(
    std::span<const PreparedObject* const> objects, Deadline /*deadline*/) const {
  return EncodeBatch(objects);
}

StatusOr<std::unique_ptr<StagedObject>> Encoder::Stage(const PreparedObject& object) const {
  return std::unique_ptr<StagedObject>(std::make_unique<UnstagedObject>(object));
}

StatusOr<std::vector<Descriptor>> Encoder::EncodeStaged(
    std::span<const StagedObject* const> objects) const {
  std::vector<const PreparedObject*> prepared;
  prepared.reserve(objects.size());
  for (const StagedObject* staged : objects) {
    const auto* unstaged = dynamic_cast<const UnstagedObject*>(staged);
    if (!unstaged) return Internal("an object staged by another encoder");
    prepared.push_back(unstaged->object);
  }
  return EncodeBatch(prepared);
}

Status Encoder::WarmUp(std::size_t /*objects*/, std::stop_token /*stop*/) const {
  return Status::Ok();
}

StatusOr<StagedBatch> StageAll(const Encoder& encoder,
                               std::span<const PreparedObject* const> objects) {
  StagedBatch batch;
  batch.owned.reserve(objects.size());
  batch.objects.reserve(objects.size());
  for (const PreparedObject* object : objects) {
    StatusOr<std::unique_ptr<StagedObject>> s = encoder.Stage(*object);
    if (!s.ok()) return s.status();
    batch.owned.push_back(std::move(s).value());
    batch.objects.push_back(batch.owned.back().get());
  }
  return batch;
}

StatusOr<std::vector<Descriptor>> EncodeByStaging(const Encoder& encoder,
                                                  std::span<const PreparedObject* const> objects) {
  StatusOr<StagedBatch> staged = StageAll(encoder, objects);
  if (!staged.ok()) return staged.status();
  return encoder.EncodeStaged(staged->objects);
}

StatusOr<Descriptor> EncodeOneByStaging(const Encoder& encoder, const PreparedObject& object) {
  const PreparedObject* one[] = {&object};
  StatusOr<std::vector<Descriptor>> d = EncodeByStaging(encoder, one);
  if (!d.ok()) return d.status();
  return std::move(d->front());
}

}  // namespace orthonet
