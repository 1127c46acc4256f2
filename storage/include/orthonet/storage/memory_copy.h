// Copying a whole memory between stores of any backend (orthonetd --copy-memory, and the
// PostgreSQL backend's Backup), and the digest that checks a copy: counts and a checksum of every
// view's id, category, encoder and descriptor, in id order.
#pragma once

#include <cstdint>
#include <string>

#include "orthonet/storage/memory_store.h"

namespace orthonet {

struct MemoryDigest {
  std::uint64_t categories = 0;
  std::uint64_t views = 0;
  std::uint64_t requests = 0;
  bool classifier = false;
  std::uint64_t checksum = 0;  // FNV-1a 64 over the views
  bool operator==(const MemoryDigest&) const = default;
  std::string ToString() const;
};

// Of one snapshot of `store`.
StatusOr<MemoryDigest> DigestMemory(const MemoryStore& store);

// Copies `from` into the empty `to` (MemoryStore::Import) and checks the copy's digest against
// the source's; returns the digest. `to` holds nothing of it when this fails before the commit.
StatusOr<MemoryDigest> CopyMemory(const MemoryStore& from, MemoryStore& to);

}  // namespace orthonet
