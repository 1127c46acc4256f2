// ClusterIndex: an inverted-file index for the nearest-view search of a very large memory. The
// views are grouped around `lists` centroids learned by k-means under the memory's own distance;
// a query measures its distance to every centroid and then scans, exactly, only the views of the
// `probe` nearest lists. Each list keeps its own contiguous copy of its descriptors, so that scan
// reads memory in order like the full scan does (rows scattered over the memory's matrix were
// measured 3-4x slower per view). The views of one object crowd around one centroid (that is what
// broke the HNSW graph into islands at 1M views, see docs/results/performance.md), which is the
// case an inverted file handles well: the answer is exact whenever the nearest view sits in a
// probed list.
#pragma once

#include "orthonet/core/status.h"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "orthonet/core/memory/descriptor_matrix.h"
#include "orthonet/core/memory/distance.h"

namespace orthonet {

struct ClusterIndexOptions {
  std::size_t lists = 1024;
  // k-means learns from at most this many views per list (a random sample of the memory).
  std::size_t sample_per_list = 32;
  std::size_t iterations = 8;
  std::uint32_t seed = 1;
  // Threads for learning and assigning; 0 = one per hardware thread.
  std::size_t threads = 0;

  // OK when every field is in its range; else INVALID_ARGUMENT naming the setting (as orthonetd
  // calls it) and what it accepts.
  Status Validate() const;
};

struct IndexHit {
  std::uint32_t row = 0;  // row of the memory's matrix
  float distance = 0;
};

class ClusterIndex {
 public:
  // cue_dimension: as DescriptorMatrix's (the lists compare the cue as the memory does).
  ClusterIndex(std::size_t dimension, DistanceKind distance,
               DescriptorPrecision precision = DescriptorPrecision::kFloat32,
               std::size_t cue_dimension = 0);

  std::size_t lists() const { return lists_.size(); }
  std::size_t rows() const { return list_of_row_.size(); }
  // Views per list, smallest and largest (balance).
  std::size_t smallest_list() const;
  std::size_t largest_list() const;

  // Learns the centroids from `rows` (k-means) and files every row under its nearest one.
  // Fewer rows than lists: one list per row.
  void Build(const DescriptorMatrix& rows, const ClusterIndexOptions& options);
  // Files row `row` (the next row: rows() before the call) under its nearest centroid.
  void Add(std::size_t row, std::span<const float> descriptor);
  // The row numbered rows()-1 was moved into `row`, and the last row dropped (the memory's
  // swap-with-last removal).
  void RemoveBySwapWithLast(std::size_t row);

  // The k nearest of the views filed under the `probe` lists nearest the query, nearest first
  // (k = 0: all of them, unordered);
  // `scanned` (if given) receives how many views were compared. The lists are scanned by up to
  // `threads` threads when they hold enough views to pay for starting them.
  std::vector<IndexHit> Search(std::span<const float> query, std::size_t probe, std::size_t k,
                               std::size_t* scanned = nullptr, std::size_t threads = 1) const;

 private:
  struct List {
    DescriptorMatrix descriptors;
    std::vector<std::uint32_t> rows;  // slot -> row of the memory
  };
  // The list whose centroid is nearest to v (where Build and Add file a view).
  std::uint32_t NearestCentroid(const float* v) const;
  // The k non-empty lists whose centroids are nearest the query, nearest first.
  std::vector<std::size_t> NearestLists(const float* query, std::size_t k) const;
  void File(std::uint32_t list, std::uint32_t row, std::span<const float> descriptor);

  std::size_t dim_;
  DistanceKind distance_;
  DescriptorPrecision precision_;
  std::size_t cue_ = 0;
  std::vector<float> centroids_;  // lists x dim_, row major
  std::vector<List> lists_;
  std::vector<std::uint32_t> list_of_row_;  // row -> list
  std::vector<std::uint32_t> slot_of_row_;  // row -> position in its list
};

}  // namespace orthonet
