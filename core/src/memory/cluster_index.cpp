#include "orthonet/core/memory/cluster_index.h"

#include "memory/run_on_threads.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <thread>

namespace orthonet {
namespace {

// Runs fn(begin, end) over [0, n) split into up to `threads` contiguous parts.
template <typename Fn>
void ParallelRanges(std::size_t n, std::size_t threads, Fn fn) {
  threads = std::max<std::size_t>(1, std::min(threads, n));
  RunOnThreads(threads, [&](std::size_t t) { fn(n * t / threads, n * (t + 1) / threads); });
}

bool ByDistance(const IndexHit& a, const IndexHit& b) {
  return a.distance < b.distance || (a.distance == b.distance && a.row < b.row);
}

}  // namespace

ClusterIndex::ClusterIndex(std::size_t dimension, DistanceKind distance,
                           DescriptorPrecision precision, std::size_t cue_dimension)
    : dim_(dimension), distance_(distance), precision_(precision), cue_(cue_dimension) {}

std::size_t ClusterIndex::smallest_list() const {
  std::size_t n = lists_.empty() ? 0 : std::numeric_limits<std::size_t>::max();
  for (const auto& l : lists_) n = std::min(n, l.rows.size());
  return n;
}

std::size_t ClusterIndex::largest_list() const {
  std::size_t n = 0;
  for (const auto& l : lists_) n = std::max(n, l.rows.size());
  return n;
}

std::uint32_t ClusterIndex::NearestCentroid(const float* v) const {
  std::uint32_t best = 0;
  float best_d = std::numeric_limits<float>::infinity();
  for (std::size_t c = 0; c < lists_.size(); ++c) {
    const float d = ComputeDistance(distance_, v, centroids_.data() + c * dim_, dim_);
    if (d < best_d) best_d = d, best = static_cast<std::uint32_t>(c);
  }
  return best;
}

std::vector<std::size_t> ClusterIndex::NearestLists(const float* query, std::size_t k) const {
  const std::size_t n = lists_.size();
  std::vector<float> d(n);
  std::vector<std::size_t> order;
  for (std::size_t c = 0; c < n; ++c) {
    if (lists_[c].rows.empty()) continue;  // emptied by removals: nothing to scan
    d[c] = ComputeDistance(distance_, query, centroids_.data() + c * dim_, dim_);
    order.push_back(c);
  }
  k = std::min(k, order.size());
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(k), order.end(),
                    [&](std::size_t a, std::size_t b) { return d[a] < d[b]; });
  order.resize(k);
  return order;
}

void ClusterIndex::Build(const DescriptorMatrix& rows, const ClusterIndexOptions& options) {
  if (rows.dimension() != dim_) throw std::invalid_argument("ClusterIndex: dimension mismatch");
  const std::size_t n = rows.rows();
  centroids_.clear();
  lists_.clear();
  list_of_row_.clear();
  slot_of_row_.clear();
  if (n == 0) return;  // nothing to learn from: no lists (Add refuses, Search finds nothing)
  const std::size_t threads =
      options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  const std::size_t k = std::max<std::size_t>(1, std::min(options.lists, n));
  std::mt19937 rng(options.seed);

  // The sample k-means learns from, and its first centroids: k distinct sample rows.
  std::vector<std::size_t> sample(n);
  std::iota(sample.begin(), sample.end(), std::size_t{0});
  std::shuffle(sample.begin(), sample.end(), rng);
  sample.resize(std::min(n, std::max(k, k * options.sample_per_list)));
  std::vector<float> data(sample.size() * dim_);
  for (std::size_t s = 0; s < sample.size(); ++s) {
    const std::vector<float> r = rows.Row(sample[s]);
    std::copy(r.begin(), r.end(), data.begin() + static_cast<std::ptrdiff_t>(s * dim_));
  }
  centroids_.assign(data.begin(), data.begin() + static_cast<std::ptrdiff_t>(k * dim_));
  lists_.clear();
  for (std::size_t c = 0; c < k; ++c)
    lists_.push_back({DescriptorMatrix(dim_, precision_, cue_), {}});

  std::vector<std::uint32_t> assignment(sample.size());
  for (std::size_t it = 0; it < options.iterations && n > k; ++it) {
    ParallelRanges(sample.size(), threads, [&](std::size_t b, std::size_t e) {
      for (std::size_t s = b; s < e; ++s) assignment[s] = NearestCentroid(&data[s * dim_]);
    });
    // New centroid = mean of its members; an empty list takes a random sample row, so every
    // list stays in use.
    std::vector<double> sum(k * dim_, 0.0);
    std::vector<std::size_t> count(k, 0);
    for (std::size_t s = 0; s < sample.size(); ++s) {
      const std::size_t c = assignment[s];
      ++count[c];
      for (std::size_t i = 0; i < dim_; ++i) sum[c * dim_ + i] += data[s * dim_ + i];
    }
    std::uniform_int_distribution<std::size_t> any(0, sample.size() - 1);
    for (std::size_t c = 0; c < k; ++c) {
      const std::size_t from = any(rng);
      for (std::size_t i = 0; i < dim_; ++i) {
        centroids_[c * dim_ + i] =
            count[c] ? static_cast<float>(sum[c * dim_ + i] / static_cast<double>(count[c]))
                     : data[from * dim_ + i];
      }
    }
  }

  // Every row under its nearest centroid.
  list_of_row_.assign(n, 0);
  ParallelRanges(n, threads, [&](std::size_t b, std::size_t e) {
    std::vector<float> r;
    for (std::size_t row = b; row < e; ++row) {
      r = rows.Row(row);
      list_of_row_[row] = NearestCentroid(r.data());
    }
  });
  std::vector<std::size_t> members(k, 0);
  for (std::size_t row = 0; row < n; ++row) ++members[list_of_row_[row]];
  for (std::size_t c = 0; c < k; ++c) lists_[c].descriptors.Reserve(members[c]);
  slot_of_row_.assign(n, 0);
  for (std::size_t row = 0; row < n; ++row) {
    const std::vector<float> r = rows.Row(row);
    List& list = lists_[list_of_row_[row]];
    slot_of_row_[row] = static_cast<std::uint32_t>(list.rows.size());
    list.rows.push_back(static_cast<std::uint32_t>(row));
    list.descriptors.Append(r);
  }
}

void ClusterIndex::Add(std::size_t row, std::span<const float> descriptor) {
  if (row != rows() || descriptor.size() != dim_ || lists_.empty()) {
    throw std::invalid_argument("ClusterIndex::Add: not the next row, or no lists built");
  }
  const std::uint32_t list = NearestCentroid(descriptor.data());
  list_of_row_.push_back(list);
  slot_of_row_.push_back(static_cast<std::uint32_t>(lists_[list].rows.size()));
  lists_[list].rows.push_back(static_cast<std::uint32_t>(row));
  lists_[list].descriptors.Append(descriptor);
}

void ClusterIndex::RemoveBySwapWithLast(std::size_t row) {
  if (row >= rows()) throw std::out_of_range("ClusterIndex::RemoveBySwapWithLast: no such row");
  const std::size_t last = rows() - 1;
  // Unfile `row`: its slot takes the last entry of its list.
  List& list = lists_[list_of_row_[row]];
  const std::uint32_t slot = slot_of_row_[row];
  const std::size_t tail = list.rows.size() - 1;
  if (slot != tail) {
    list.descriptors.CopyRow(tail, slot);
    list.rows[slot] = list.rows[tail];
    slot_of_row_[list.rows[slot]] = slot;
  }
  list.rows.pop_back();
  list.descriptors.PopBack();
  if (row != last) {
    // The memory's last row now lives at `row`.
    lists_[list_of_row_[last]].rows[slot_of_row_[last]] = static_cast<std::uint32_t>(row);
    list_of_row_[row] = list_of_row_[last];
    slot_of_row_[row] = slot_of_row_[last];
  }
  list_of_row_.pop_back();
  slot_of_row_.pop_back();
}

std::vector<IndexHit> ClusterIndex::Search(std::span<const float> query, std::size_t probe,
                                           std::size_t k, std::size_t* scanned,
                                           std::size_t threads) const {
  if (query.size() != dim_) throw std::invalid_argument("ClusterIndex::Search: dimension mismatch");
  const std::vector<std::size_t> probed =
      lists_.empty() ? std::vector<std::size_t>{} : NearestLists(query.data(), probe);
  std::size_t compared = 0;
  for (std::size_t l : probed) compared += lists_[l].rows.size();
  if (scanned) *scanned = compared;
  // Below ~1.6k views of 1280 values a thread costs more than it saves (as in InstanceMemory).
  if (compared * dim_ < (std::size_t{1} << 21)) threads = 1;
  threads = std::max<std::size_t>(1, std::min(threads, probed.size()));
  // Each thread scans every threads-th probed list and keeps its own k best.
  std::vector<std::vector<IndexHit>> best(threads);
  auto scan = [&](std::size_t t) {
    std::vector<float> d;
    std::vector<IndexHit>& hits = best[t];
    for (std::size_t i = t; i < probed.size(); i += threads) {
      const List& list = lists_[probed[i]];
      d.resize(list.rows.size());
      list.descriptors.Distances(distance_, query, 0, list.rows.size(), d.data());
      for (std::size_t s = 0; s < d.size(); ++s) hits.push_back({list.rows[s], d[s]});
      if (k > 0 && hits.size() > 4 * k + 1024) {  // keep the buffer bounded
        std::nth_element(hits.begin(), hits.begin() + static_cast<std::ptrdiff_t>(k), hits.end(),
                         ByDistance);
        hits.resize(k);
      }
    }
  };
  RunOnThreads(threads, scan);
  std::vector<IndexHit> hits = std::move(best[0]);
  for (std::size_t t = 1; t < threads; ++t) hits.insert(hits.end(), best[t].begin(), best[t].end());
  if (k == 0) return hits;
  k = std::min(k, hits.size());
  std::partial_sort(hits.begin(), hits.begin() + static_cast<std::ptrdiff_t>(k), hits.end(),
                    ByDistance);
  hits.resize(k);
  return hits;
}

Status ClusterIndexOptions::Validate() const {
  if (lists < 1 || sample_per_list < 1 || iterations < 1) {
    return InvalidArgument("a cluster index needs at least 1 list, sample and iteration");
  }
  return Status::Ok();
}

}  // namespace orthonet
