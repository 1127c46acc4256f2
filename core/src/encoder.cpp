#include "orthonet/core/encoder.h"

namespace orthonet {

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

}  // namespace orthonet
