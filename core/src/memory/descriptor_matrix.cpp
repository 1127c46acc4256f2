#include "orthonet/core/memory/descriptor_matrix.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "memory/distance_kernels.h"
#include "memory/half_float.h"

namespace orthonet {

const char* PrecisionName(DescriptorPrecision precision) {
  return precision == DescriptorPrecision::kFloat16 ? "float16" : "float32";
}

std::optional<DescriptorPrecision> ParsePrecision(std::string_view name) {
  if (name == "float32" || name == "f32") return DescriptorPrecision::kFloat32;
  if (name == "float16" || name == "f16") return DescriptorPrecision::kFloat16;
  return std::nullopt;
}

Status CheckRepresentable(std::span<const float> descriptor, DescriptorPrecision precision) {
  for (std::size_t i = 0; i < descriptor.size(); ++i) {
    const float v = descriptor[i];
    const bool finite = std::isfinite(v);
    if (finite && (precision != DescriptorPrecision::kFloat16 || std::fabs(v) <= kFloat16Largest)) {
      continue;
    }
    std::ostringstream what;
    what << "descriptor value " << i << " is " << v;
    if (!finite) return Internal(what.str() + ", not a finite number");
    what << ", beyond the largest a float16 memory holds (" << kFloat16Largest
         << "): lower colour_weight (a stored memory: --reencode), or use memory_precision float32 "
            "(the database keeps float32 either way)";
    return FailedPrecondition(what.str());
  }
  return Status::Ok();
}

DescriptorMatrix::DescriptorMatrix(std::size_t dimension, DescriptorPrecision precision,
                                   std::size_t cue_dimension)
    : dim_(dimension), precision_(precision), cue_(std::min(cue_dimension, dimension)) {}

std::size_t DescriptorMatrix::bytes_per_row() const {
  return dim_ * (precision_ == DescriptorPrecision::kFloat16 ? 2 : 4);
}

namespace {

// Whether the last `cue` of `values` hold anything (all zero: the view has no cue).
bool HasCue(const float* values, std::size_t dim, std::size_t cue) {
  for (std::size_t i = dim - cue; i < dim; ++i) {
    if (values[i] != 0) return true;
  }
  return false;
}

// Asks Linux to back a large block with 2 MiB pages. Filling 512 MB of fresh 4 KiB pages costs
// 131k page faults (measured: most of a 100k-view start-up in a VM); huge pages cost 256.
void AdviseHugePages(const void* data, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = 2u << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t last = (begin + bytes) & ~(kHuge - 1);
  if (last > first) {
    // Advice only: if the kernel declines, the memory works the same.
    madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
  }
#else
  (void)data;
  (void)bytes;
#endif
}

}  // namespace

void DescriptorMatrix::Reserve(std::size_t rows) {
  if (precision_ == DescriptorPrecision::kFloat16) {
    f16_.reserve(rows * dim_);
    AdviseHugePages(f16_.data(), f16_.capacity() * sizeof(std::uint16_t));
  } else {
    f32_.reserve(rows * dim_);
    AdviseHugePages(f32_.data(), f32_.capacity() * sizeof(float));
  }
}

void DescriptorMatrix::Append(std::span<const float> descriptor) {
  if (descriptor.size() != dim_) {
    throw std::invalid_argument("descriptor has " + std::to_string(descriptor.size()) +
                                " values, the matrix holds rows of " + std::to_string(dim_));
  }
  if (precision_ == DescriptorPrecision::kFloat16) {
    const std::size_t at = f16_.size();
    f16_.resize(at + dim_);  // amortised growth; Reserve() avoids it when the count is known
    kernels::FloatsToHalves(descriptor.data(), dim_, f16_.data() + at);
  } else {
    f32_.insert(f32_.end(), descriptor.begin(), descriptor.end());
  }
  if (cue_ > 0) has_cue_.push_back(HasCue(descriptor.data(), dim_, cue_) ? 1 : 0);
  ++rows_;
}

void DescriptorMatrix::CopyRow(std::size_t from, std::size_t to) {
  const auto f = static_cast<std::ptrdiff_t>(from * dim_),
             t = static_cast<std::ptrdiff_t>(to * dim_);
  const auto n = static_cast<std::ptrdiff_t>(dim_);
  if (precision_ == DescriptorPrecision::kFloat16) {
    std::copy(f16_.begin() + f, f16_.begin() + f + n, f16_.begin() + t);
  } else {
    std::copy(f32_.begin() + f, f32_.begin() + f + n, f32_.begin() + t);
  }
  if (cue_ > 0) has_cue_[to] = has_cue_[from];
}

void DescriptorMatrix::PopBack() {
  if (rows_ == 0) return;
  --rows_;
  if (cue_ > 0) has_cue_.pop_back();
  if (precision_ == DescriptorPrecision::kFloat16) {
    f16_.resize(rows_ * dim_);
  } else {
    f32_.resize(rows_ * dim_);
  }
}

void DescriptorMatrix::Clear() {
  rows_ = 0;
  f32_.clear();
  f16_.clear();
  has_cue_.clear();
}

std::vector<float> DescriptorMatrix::Row(std::size_t r) const {
  if (precision_ == DescriptorPrecision::kFloat32) {
    return {f32_.begin() + static_cast<std::ptrdiff_t>(r * dim_),
            f32_.begin() + static_cast<std::ptrdiff_t>((r + 1) * dim_)};
  }
  std::vector<float> out(dim_);
  DecodeHalfRow(r, out.data());
  return out;
}

void DescriptorMatrix::DecodeHalfRow(std::size_t r, float* out) const {
  for (std::size_t i = 0; i < dim_; ++i) out[i] = HalfToFloat(f16_[r * dim_ + i]);
}

void DescriptorMatrix::Distances(DistanceKind kind, std::span<const float> query, std::size_t begin,
                                 std::size_t end, float* out) const {
  const float* q = query.data();
  const std::size_t head = dim_ - cue_;
  const bool query_cue = cue_ > 0 && HasCue(q, dim_, cue_);
  // Row r's distance over [from, from + n) of its values.
  auto part = [&](std::size_t r, std::size_t from, std::size_t n, float* scratch) {
    if (kind == DistanceKind::kChiSquared) {
      return precision_ == DescriptorPrecision::kFloat16
                 ? kernels::ChiSquaredF16(q + from, f16_.data() + r * dim_ + from, n)
                 : kernels::ChiSquaredF32(q + from, f32_.data() + r * dim_ + from, n);
    }
    if (precision_ == DescriptorPrecision::kFloat32) {
      return ComputeDistance(kind, q + from, f32_.data() + r * dim_ + from, n);
    }
    for (std::size_t i = 0; i < n; ++i) scratch[i] = HalfToFloat(f16_[r * dim_ + from + i]);
    return ComputeDistance(kind, q + from, scratch, n);
  };
  std::vector<float> scratch(
      kind == DistanceKind::kChiSquared || precision_ == DescriptorPrecision::kFloat32 ? 0 : dim_);
  for (std::size_t r = begin; r < end; ++r) {
    float d = part(r, 0, head, scratch.data());
    if (query_cue && has_cue_[r]) d += part(r, head, cue_, scratch.data());
    out[r - begin] = d;
  }
}

}  // namespace orthonet
