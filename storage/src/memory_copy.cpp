#include "orthonet/storage/memory_copy.h"

#include <cstring>

#include "orthonet/core/status_macros.h"

namespace orthonet {
namespace {

// FNV-1a, 64 bits: a checksum to compare two copies, not a defence against anyone.
class Fnv {
 public:
  void Add(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      h_ ^= p[i];
      h_ *= 0x100000001b3ull;
    }
  }
  void Add(std::string_view s) {
    const std::uint64_t n = s.size();
    Add(&n, sizeof n);
    Add(s.data(), s.size());
  }
  std::uint64_t value() const { return h_; }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ull;
};

// Counts and checksums what passes through it, and hands it on to `next` (if any).
class DigestSink final : public MemoryExport {
 public:
  explicit DigestSink(MemoryExport* next = nullptr) : next_(next) {}
  Status Category(const StoredCategory& c) override {
    ++digest_.categories;
    return next_ ? next_->Category(c) : Status::Ok();
  }
  Status View(const StoredView& v) override {
    ++digest_.views;
    fnv_.Add(&v.id, sizeof v.id);
    fnv_.Add(v.category);
    fnv_.Add(v.encoder);
    fnv_.Add(v.descriptor.data(), v.descriptor.size() * sizeof(float));
    fnv_.Add(v.xyz.data(), v.xyz.size() * sizeof(float));
    fnv_.Add(v.object);
    return next_ ? next_->View(v) : Status::Ok();
  }
  Status Request(const StoredRequest& r) override {
    ++digest_.requests;
    return next_ ? next_->Request(r) : Status::Ok();
  }
  Status Classifier(const ClassifierRecord& r) override {
    digest_.classifier = true;
    return next_ ? next_->Classifier(r) : Status::Ok();
  }
  MemoryDigest digest() const {
    MemoryDigest d = digest_;
    d.checksum = fnv_.value();
    return d;
  }

 private:
  MemoryExport* next_;
  MemoryDigest digest_;
  Fnv fnv_;
};

}  // namespace

std::string MemoryDigest::ToString() const {
  char sum[17];
  std::snprintf(sum, sizeof sum, "%016llx", static_cast<unsigned long long>(checksum));
  return std::to_string(categories) + " categories, " + std::to_string(views) + " views, " +
         std::to_string(requests) + " request ids, " + (classifier ? "a" : "no") +
         " classifier head, checksum " + sum;
}

StatusOr<MemoryDigest> DigestMemory(const MemoryStore& store) {
  DigestSink sink;
  ORTHONET_RETURN_IF_ERROR(store.Export(sink));
  return sink.digest();
}

StatusOr<MemoryDigest> CopyMemory(const MemoryStore& from, MemoryStore& to) {
  MemoryDigest sent;
  ORTHONET_RETURN_IF_ERROR(to.Import([&](MemoryExport& into) {
    DigestSink sink(&into);
    Status s = from.Export(sink);
    sent = sink.digest();
    return s;
  }));
  ORTHONET_ASSIGN_OR_RETURN(MemoryDigest arrived, DigestMemory(to));
  if (!(arrived == sent)) {
    return Internal("the copy in " + RedactedLocation(to.path()) + " differs from its source " +
                    RedactedLocation(from.path()) + ": sent " + sent.ToString() + ", stored " +
                    arrived.ToString());
  }
  return arrived;
}

}  // namespace orthonet
