// DescriptorMatrix: the stored views' descriptors as one contiguous row-major block, in float32 or
// float16. A nearest-view scan reads every row once, so it is bound by memory bandwidth: float16
// halves both the RAM per view and the scan time (measured in orthonet_stage_benchmark), at a
// precision of ~3 significant digits (accuracy impact in docs/results/performance.md).
#pragma once

#include "orthonet/core/status.h"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "orthonet/core/memory/distance.h"

namespace orthonet {

enum class DescriptorPrecision { kFloat32, kFloat16 };

const char* PrecisionName(DescriptorPrecision precision);
std::optional<DescriptorPrecision> ParsePrecision(std::string_view name);

// The largest magnitude a float16 memory holds (binary16's largest finite value).
constexpr float kFloat16Largest = 65504.0f;
// Whether a memory of `precision` can hold the descriptor: INTERNAL for a value that is not a
// number or infinite (an encoder's fault), FAILED_PRECONDITION for one beyond kFloat16Largest in
// float16, naming the value, its index and the settings to change. float16 would store such a
// value as infinity, and every chi-squared distance to it would be NaN: the view could never be
// found.
Status CheckRepresentable(std::span<const float> descriptor, DescriptorPrecision precision);

class DescriptorMatrix {
 public:
  // `cue_dimension`: the last values of each row are an optional cue (colour): a row whose cue
  // values are all zero has none, and the cue is compared only when the query and the row both
  // have one (a view without colour is compared with a coloured one on shape alone).
  DescriptorMatrix(std::size_t dimension, DescriptorPrecision precision,
                   std::size_t cue_dimension = 0);

  std::size_t dimension() const { return dim_; }
  std::size_t cue_dimension() const { return cue_; }
  DescriptorPrecision precision() const { return precision_; }
  std::size_t rows() const { return rows_; }
  std::size_t bytes_per_row() const;

  // Room for `rows` rows in total (start-up knows the count: no regrowth copies).
  void Reserve(std::size_t rows);
  // Appends a row of dimension() values (rounded to the nearest half in float16).
  void Append(std::span<const float> descriptor);
  // Overwrites row `to` with row `from` (swap-with-last removal).
  void CopyRow(std::size_t from, std::size_t to);
  void PopBack();
  void Clear();
  // Row r as floats (what the scan compares against).
  std::vector<float> Row(std::size_t r) const;

  // out[r - begin] = distance(query, row r) for r in [begin, end): over the values before the cue,
  // plus over the cue's when both have one.
  void Distances(DistanceKind kind, std::span<const float> query, std::size_t begin,
                 std::size_t end, float* out) const;

 private:
  // Row r of the float16 block as floats (dimension() of them into out).
  void DecodeHalfRow(std::size_t r, float* out) const;

  std::size_t dim_;
  DescriptorPrecision precision_;
  std::size_t cue_;
  std::vector<std::uint8_t> has_cue_;  // per row, when cue_ > 0
  std::size_t rows_ = 0;
  std::vector<float> f32_;
  std::vector<std::uint16_t> f16_;
};

}  // namespace orthonet
