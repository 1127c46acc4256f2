#include "orthonet/core/memory/instance_memory.h"

#include <unordered_set>

#include "memory/half_float.h"
#include "memory/run_on_threads.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>

namespace orthonet {

const char* SearchIndexName(SearchIndex index) {
  return index == SearchIndex::kClusters ? "clusters" : "exact";
}

std::optional<SearchIndex> ParseSearchIndex(std::string_view name) {
  if (name == "exact") return SearchIndex::kExact;
  if (name == "clusters") return SearchIndex::kClusters;
  return std::nullopt;
}

InstanceMemory::InstanceMemory(std::size_t dimension, DistanceKind distance, SearchOptions options,
                               std::size_t frames, std::size_t cue_dimension)
    : dim_(dimension),
      frames_(frames),
      distance_(distance),
      options_(options),
      matrix_(dimension, options.precision, cue_dimension) {
  if (frames_ == 0) throw std::invalid_argument("a stored view needs at least one frame");
  set_search_threads(options.threads);
}

void InstanceMemory::set_search_threads(std::size_t threads) {
  options_.threads = threads != 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
}

std::size_t InstanceMemory::num_categories() const {
  return static_cast<std::size_t>(std::count_if(category_counts_.begin(), category_counts_.end(),
                                                [](auto c) { return c > 0; }));
}

void InstanceMemory::Reserve(std::size_t views) {
  matrix_.Reserve(views * frames_);
  view_ids_.reserve(views * frames_);
  row_category_.reserve(views * frames_);
  row_object_.reserve(views * frames_);
  row_of_view_.reserve(views);
}

void InstanceMemory::Add(std::uint64_t view_id, std::string_view category,
                         std::span<const float> descriptor, std::uint64_t object) {
  if (descriptor.size() != dim_ * frames_) {
    throw std::invalid_argument("descriptor has " + std::to_string(descriptor.size()) +
                                " values, memory expects " + std::to_string(dim_ * frames_));
  }
  if (row_of_view_.count(view_id) != 0) {
    throw std::invalid_argument("view " + std::to_string(view_id) + " is already in memory");
  }
  auto [it, inserted] = category_index_.try_emplace(
      std::string(category), static_cast<std::uint32_t>(category_names_.size()));
  if (inserted) {
    category_names_.emplace_back(category);
    category_counts_.push_back(0);
  }
  const std::size_t first = view_ids_.size();
  try {
    for (std::size_t f = 0; f < frames_; ++f) {
      const std::span<const float> frame = descriptor.subspan(f * dim_, dim_);
      view_ids_.push_back(view_id);
      row_category_.push_back(it->second);
      row_object_.push_back(object);
      matrix_.Append(frame);
      if (index_) {
        try {
          index_->Add(matrix_.rows() - 1, frame);
        } catch (const std::exception&) {
          index_.reset();  // out of memory mid-way: the exact scan is slower but never wrong
        }
      }
    }
    row_of_view_[view_id] = first;
  } catch (...) {
    // Out of memory with some of the frames stored: none stay, so every view stays whole.
    view_ids_.resize(first);
    row_category_.resize(first);
    row_object_.resize(first);
    while (matrix_.rows() > first) matrix_.PopBack();
    index_.reset();
    throw;
  }
  ++category_counts_[it->second];
}

bool InstanceMemory::BuildIndex() {
  index_.reset();
  // The index files descriptors (rows), so a memory of four frames per view counts four.
  const std::size_t rows = view_ids_.size();
  if (options_.index != SearchIndex::kClusters || rows < kIndexMinDescriptors) return false;
  // The usual inverted-file rule: about sqrt(rows) lists, a power of two.
  const auto lists = std::size_t{1}
                     << static_cast<int>(std::lround(std::log2(std::sqrt(double(rows)))));
  auto index =
      std::make_unique<ClusterIndex>(dim_, distance_, matrix_.precision(), matrix_.cue_dimension());
  index->Build(matrix_, {.lists = lists, .threads = options_.threads});
  index_ = std::move(index);
  return true;
}

void InstanceMemory::RemoveViewAt(std::size_t first) {
  --category_counts_[row_category_[first]];
  row_of_view_.erase(view_ids_[first]);
  // Each row swaps with the last one, last frame first: the last view's frame f lands on this
  // view's frame f, so views stay whole and in frame order. O(frames x dim); the order of views
  // does not matter for search.
  for (std::size_t f = frames_; f-- > 0;) {
    const std::size_t row = first + f, last = view_ids_.size() - 1;
    if (index_) index_->RemoveBySwapWithLast(row);
    if (row != last) {
      matrix_.CopyRow(last, row);
      view_ids_[row] = view_ids_[last];
      row_category_[row] = row_category_[last];
      row_object_[row] = row_object_[last];
    }
    view_ids_.pop_back();
    row_category_.pop_back();
    row_object_.pop_back();
    matrix_.PopBack();
  }
  if (first < view_ids_.size()) row_of_view_[view_ids_[first]] = first;  // the view moved here
}

bool InstanceMemory::RemoveView(std::uint64_t view_id) {
  auto it = row_of_view_.find(view_id);
  if (it == row_of_view_.end()) return false;
  RemoveViewAt(it->second);
  return true;
}

std::size_t InstanceMemory::RemoveCategory(std::string_view category) {
  auto it = category_index_.find(std::string(category));
  if (it == category_index_.end()) return 0;
  const std::uint32_t index = it->second;
  std::size_t removed = 0;
  // From the end, so that the view moved into a freed place has been looked at already.
  for (std::size_t end = view_ids_.size(); end >= frames_; end -= frames_) {
    const std::size_t first = end - frames_;
    if (row_category_[first] == index) {
      RemoveViewAt(first);
      ++removed;
    }
  }
  return removed;
}

std::size_t InstanceMemory::RenameCategory(std::string_view from, std::string_view to) {
  auto it = category_index_.find(std::string(from));
  if (it == category_index_.end() || from == to) return 0;
  const std::uint32_t source = it->second;
  auto [target, inserted] = category_index_.try_emplace(
      std::string(to), static_cast<std::uint32_t>(category_names_.size()));
  if (inserted) {
    category_names_.emplace_back(to);
    category_counts_.push_back(0);
  }
  std::size_t moved = 0;  // rows
  for (std::uint32_t& c : row_category_) {
    if (c == source) {
      c = target->second;
      ++moved;
    }
  }
  moved /= frames_;
  category_counts_[target->second] += moved;
  category_counts_[source] = 0;
  return moved;
}

void InstanceMemory::Clear() {
  index_.reset();
  matrix_.Clear();
  view_ids_.clear();
  row_category_.clear();
  row_object_.clear();
  category_names_.clear();
  category_counts_.clear();
  category_index_.clear();
  row_of_view_.clear();
}

std::size_t InstanceMemory::CategoryViews(std::string_view category) const {
  auto it = category_index_.find(std::string(category));
  return it == category_index_.end() ? 0 : category_counts_[it->second];
}

std::vector<std::string> InstanceMemory::CategoryNames() const {
  std::vector<std::string> out;
  for (std::size_t c = 0; c < category_names_.size(); ++c) {
    if (category_counts_[c] > 0) out.push_back(category_names_[c]);
  }
  return out;
}

std::vector<std::size_t> InstanceMemory::CategoryFirstRows(std::uint32_t category) const {
  std::vector<std::size_t> firsts;
  for (std::size_t row = 0; row < view_ids_.size(); row += frames_) {
    if (row_category_[row] == category) firsts.push_back(row);
  }
  return firsts;
}

std::vector<float> InstanceMemory::NearestViewDistances(std::span<const float> query,
                                                        const std::vector<std::size_t>& firsts,
                                                        std::size_t skip, std::size_t k,
                                                        std::uint64_t skip_object) const {
  std::vector<float> views;  // each view at its nearest frame
  views.reserve(firsts.size());
  std::vector<float> d(frames_);
  for (std::size_t first : firsts) {
    if (first == skip || (skip_object != 0 && row_object_[first] == skip_object)) continue;
    matrix_.Distances(distance_, query, first, first + frames_, d.data());  // a view's frames
    float nearest = std::numeric_limits<float>::infinity();
    for (float x : d) nearest = x < nearest ? x : nearest;  // NaN never wins, as in Classify
    if (nearest < std::numeric_limits<float>::infinity()) views.push_back(nearest);
  }
  k = std::min(std::max<std::size_t>(k, 1), views.size());
  std::partial_sort(views.begin(), views.begin() + static_cast<std::ptrdiff_t>(k), views.end());
  views.resize(k);
  return views;
}

std::vector<std::vector<float>> InstanceMemory::LeaveOneOutDistances(std::string_view category,
                                                                     std::size_t sample,
                                                                     std::size_t neighbours) const {
  auto it = category_index_.find(std::string(category));
  if (it == category_index_.end() || category_counts_[it->second] < 2 || sample == 0) return {};
  const std::vector<std::size_t> firsts = CategoryFirstRows(it->second);
  const std::size_t n = firsts.size(), take = std::min(sample, n);
  std::vector<std::vector<float>> out;
  out.reserve(take);
  for (std::size_t s = 0; s < take; ++s) {
    const std::size_t me = firsts[s * n / take];
    // The other views of its own object left out too: they are the same thing seen again.
    std::vector<float> d =
        NearestViewDistances(matrix_.Row(me), firsts, me, neighbours, row_object_[me]);
    if (!d.empty()) out.push_back(std::move(d));
  }
  return out;
}

std::size_t InstanceMemory::CategoryObjects(std::string_view category) const {
  auto it = category_index_.find(std::string(category));
  if (it == category_index_.end()) return 0;
  std::unordered_set<std::uint64_t> objects;
  std::size_t alone = 0;
  for (std::size_t row = 0; row < view_ids_.size(); row += frames_) {
    if (row_category_[row] != it->second) continue;
    if (row_object_[row] == 0) {
      ++alone;
    } else {
      objects.insert(row_object_[row]);
    }
  }
  return alone + objects.size();
}

float InstanceMemory::DistanceToCategory(std::span<const float> query, std::string_view category,
                                         std::size_t neighbours) const {
  auto it = category_index_.find(std::string(category));
  if (it == category_index_.end() || query.size() != dim_) {
    return std::numeric_limits<float>::infinity();
  }
  std::vector<float> rounded;  // as VisitDistances: a float16 memory compares at its precision
  if (options_.precision == DescriptorPrecision::kFloat16) {
    rounded.reserve(query.size());
    for (float v : query) rounded.push_back(HalfToFloat(FloatToHalf(v)));
    query = rounded;
  }
  // Counted as the local mean counts (all but the farthest of a few views), which is also what
  // the leave-one-out calibration, seeing the category less the view's object, measured.
  const std::vector<std::size_t> firsts = CategoryFirstRows(it->second);
  const std::vector<float> nearest = NearestViewDistances(
      query, firsts, view_ids_.size(), LocalMeanCount(firsts.size(), neighbours));
  if (nearest.empty()) return std::numeric_limits<float>::infinity();
  double sum = 0;
  for (float d : nearest) sum += d;
  return static_cast<float>(sum / static_cast<double>(nearest.size()));
}

std::vector<float> InstanceMemory::ScanDistances(std::span<const float> query) const {
  const std::size_t rows = view_ids_.size();
  std::vector<float> d(rows);
  const std::size_t threads =
      rows * dim_ < kParallelScanValues ? 1 : std::min(options_.threads, rows);
  if (threads <= 1) {
    matrix_.Distances(distance_, query, 0, rows, d.data());
    return d;
  }
  // Contiguous slices, one per thread; the caller's thread takes the first.
  RunOnThreads(threads, [&](std::size_t t) {
    const std::size_t begin = rows * t / threads, end = rows * (t + 1) / threads;
    matrix_.Distances(distance_, query, begin, end, d.data() + begin);
  });
  return d;
}

template <typename Fn>
void InstanceMemory::VisitDistances(std::span<const float> query, Fn&& fn) const {
  // A float16 memory compares the query at the precision it keeps the views: a view taught from
  // the same cloud is then at distance 0, and both sides of every distance are rounded alike.
  std::vector<float> rounded;
  if (options_.precision == DescriptorPrecision::kFloat16) {
    rounded.reserve(query.size());
    for (float v : query) rounded.push_back(HalfToFloat(FloatToHalf(v)));
    query = rounded;
  }
  if (index_) {
    const std::vector<IndexHit> hits =
        index_->Search(query, options_.index_probe, 0, nullptr, options_.threads);
    for (const IndexHit& h : hits) {
      if (std::isfinite(h.distance)) fn(std::size_t{h.row}, h.distance);
    }
    if (!hits.empty()) return;  // else every list is empty (so is the memory)
  }
  const std::vector<float> dist = ScanDistances(query);
  for (std::size_t row = 0; row < dist.size(); ++row) {
    if (std::isfinite(dist[row])) fn(row, dist[row]);
  }
}

template <typename Fn>
void InstanceMemory::VisitViewDistances(std::span<const float> query, Fn&& fn) const {
  if (frames_ == 1) {
    VisitDistances(query, fn);
    return;
  }
  // Each view's nearest frame, views in row order (as the exact scan gives them). The exact scan
  // gives every row; the cluster index only the rows of its probed lists (of a view, some frames
  // may be there and others not), in its own order.
  if (!index_) {
    std::vector<float> by_view(num_views(), std::numeric_limits<float>::infinity());
    VisitDistances(query, [&](std::size_t row, float d) {
      float& v = by_view[row / frames_];
      v = std::min(v, d);
    });
    for (std::size_t v = 0; v < by_view.size(); ++v) {
      if (std::isfinite(by_view[v])) fn(v * frames_, by_view[v]);  // a view with a finite frame
    }
    return;
  }
  std::vector<std::pair<std::size_t, float>> hits;  // (view, distance)
  VisitDistances(query, [&](std::size_t row, float d) { hits.emplace_back(row / frames_, d); });
  std::sort(hits.begin(), hits.end());
  for (std::size_t i = 0; i < hits.size(); ++i) {
    if (i == 0 || hits[i].first != hits[i - 1].first) fn(hits[i].first * frames_, hits[i].second);
  }
}

std::vector<Neighbour> InstanceMemory::Nearest(std::span<const float> query, std::size_t k) const {
  if (query.size() != dim_) return {};
  std::vector<std::pair<float, std::size_t>> d;
  d.reserve(num_views());
  VisitViewDistances(query, [&](std::size_t row, float dist) { d.emplace_back(dist, row); });
  k = std::min(k, d.size());
  std::partial_sort(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(k), d.end());
  std::vector<Neighbour> out;
  for (std::size_t i = 0; i < k; ++i) {
    out.push_back(
        {category_names_[row_category_[d[i].second]], d[i].first, view_ids_[d[i].second]});
  }
  return out;
}

Classification InstanceMemory::Classify(std::span<const float> query, std::size_t top_k,
                                        float unknown_distance, std::size_t neighbours,
                                        VoteRule rule) const {
  Classification out;
  if (view_ids_.empty() || query.size() != dim_) return out;

  // Best view per category from one scan; the k nearest views are kept for the vote, or the k
  // nearest of each category for the local mean.
  constexpr float kInf = std::numeric_limits<float>::infinity();
  const bool majority = neighbours > 1 && rule == VoteRule::kMajority;
  const bool local_mean = neighbours > 1 && rule == VoteRule::kLocalMean;
  std::vector<float> best(category_names_.size(), kInf);
  std::vector<std::size_t> best_row(category_names_.size(), 0);
  std::vector<std::pair<float, std::uint32_t>> nearest;
  if (majority) nearest.reserve(num_views());
  LocalMeanScores means(local_mean ? category_names_.size() : 0, neighbours);
  VisitViewDistances(query, [&](std::size_t row, float d) {
    const std::uint32_t c = row_category_[row];
    if (d < best[c]) {
      best[c] = d;
      best_row[c] = row;
    }
    if (majority) nearest.emplace_back(d, c);
    if (local_mean) means.Add(d, c);
  });
  // The score that ranks categories: the nearest view, or the local mean.
  std::vector<float> mean_score;
  if (local_mean) {
    mean_score.resize(best.size());
    for (std::uint32_t c = 0; c < mean_score.size(); ++c) mean_score[c] = means.Score(c);
  }
  const std::vector<float>& score = local_mean ? mean_score : best;
  std::vector<std::uint32_t> ranked;
  for (std::uint32_t c = 0; c < best.size(); ++c) {
    if (best[c] < kInf) ranked.push_back(c);
  }
  // No view at a finite distance (a query or views that are not numbers): nothing to answer.
  if (ranked.empty()) return out;
  // Ties broken by name so that answers do not depend on insertion order.
  std::sort(ranked.begin(), ranked.end(), [&](std::uint32_t a, std::uint32_t b) {
    return score[a] != score[b] ? score[a] < score[b] : category_names_[a] < category_names_[b];
  });
  if (majority) {
    // Majority of the k nearest views moves its category to the front.
    const std::size_t k = std::min(neighbours, nearest.size());
    std::partial_sort(nearest.begin(), nearest.begin() + static_cast<std::ptrdiff_t>(k),
                      nearest.end());
    std::unordered_map<std::uint32_t, std::pair<int, float>> votes;
    for (std::size_t i = 0; i < k; ++i) {
      votes[nearest[i].second].first += 1;
      votes[nearest[i].second].second += nearest[i].first;
    }
    std::uint32_t winner = ranked[0];
    std::pair<int, float> best_vote{-1, 0.0f};
    for (const auto& [c, v] : votes) {
      if (v.first > best_vote.first ||
          (v.first == best_vote.first && v.second < best_vote.second) ||
          (v.first == best_vote.first && v.second == best_vote.second &&
           category_names_[c] < category_names_[winner])) {
        best_vote = v;
        winner = c;
      }
    }
    std::stable_partition(ranked.begin(), ranked.end(),
                          [&](std::uint32_t c) { return c == winner; });
  }
  for (std::size_t i = 0; i < ranked.size() && i < std::max<std::size_t>(top_k, 1); ++i) {
    const std::uint32_t c = ranked[i];
    out.candidates.push_back({category_names_[c], best[c], view_ids_[best_row[c]]});
  }

  const float d1 = best[ranked[0]];
  out.distance = d1;
  const bool thresholded = unknown_distance > 0;
  out.known = !thresholded || d1 <= unknown_distance;
  if (!out.known) return out;
  out.category = category_names_[ranked[0]];
  // Confidence compares the scores the answer was ranked by (the nearest views by default).
  const float s1 = score[ranked[0]];
  const float d2 = ranked.size() > 1 ? score[ranked[1]] : (thresholded ? unknown_distance : kInf);
  if (d2 == kInf) {
    out.confidence = 1.0f;
  } else if (d2 > 0) {
    out.confidence = std::clamp(1.0f - s1 / d2, 0.0f, 1.0f);
  }
  return out;
}

std::vector<CategoryScore> InstanceMemory::ScoreCategories(std::span<const float> query,
                                                           std::size_t rank_neighbours,
                                                           std::size_t novelty_neighbours) const {
  std::vector<CategoryScore> out;
  if (view_ids_.empty() || query.size() != dim_) return out;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  const std::size_t n = category_names_.size();
  std::vector<float> best(n, kInf);
  std::vector<std::size_t> best_row(n, 0);
  LocalMeanScores rank(n, rank_neighbours);
  const bool same = rank_neighbours == novelty_neighbours;
  LocalMeanScores novelty(same ? 0 : n, novelty_neighbours);
  VisitViewDistances(query, [&](std::size_t row, float d) {
    const std::uint32_t c = row_category_[row];
    if (d < best[c]) {
      best[c] = d;
      best_row[c] = row;
    }
    rank.Add(d, c);
    if (!same) novelty.Add(d, c);
  });
  for (std::uint32_t c = 0; c < n; ++c) {
    if (!(best[c] < kInf)) continue;
    const float r = rank.Score(c);
    out.push_back({category_names_[c], category_counts_[c], best[c], view_ids_[best_row[c]], r,
                   same ? r : novelty.Score(c)});
  }
  return out;
}

Status SearchOptions::Validate() const {
  if (index_probe < 1) return InvalidArgument("index_probe must be at least 1");
  return Status::Ok();
}

}  // namespace orthonet
