// InstanceMemory: the in-RAM instance-based category model (paper section IV). A category is the
// set of its stored views; a query is classified by its nearest view. Descriptors live in one
// contiguous matrix (DescriptorMatrix, float32 or float16); one exact scan per query computes every
// distance, split over threads when the memory is large. Not thread safe: the owner serialises
// writes and may share reads (see server/learned_memory.h).
#pragma once

#include "orthonet/core/status.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "orthonet/core/memory/cluster_index.h"
#include "orthonet/core/memory/descriptor_matrix.h"
#include "orthonet/core/memory/distance.h"
#include "orthonet/core/memory/vote_rule.h"

namespace orthonet {

struct Neighbour {
  std::string category;
  float distance = 0;
  std::uint64_t view_id = 0;
};

struct Classification {
  bool known = false;
  std::string category = "unknown";
  float distance = 0;    // to the nearest view (0 if the memory is empty)
  float confidence = 0;  // 1 - d1 / d2, see proto RecognizeResponse.confidence
  // distance over the category's own spread (open_set.h); 0 when the memory is not calibrated.
  float novelty = 0;
  std::vector<Neighbour> candidates;  // best view per category, nearest first, at most top_k
};

// One category as one query sees it (InstanceMemory::ScoreCategories).
struct CategoryScore {
  std::string category;
  std::size_t views = 0;  // the category's stored views
  float nearest = 0;      // distance to its nearest view
  std::uint64_t nearest_view = 0;
  float rank_mean = 0;     // local mean over its rank_neighbours nearest views (LocalMeanCount)
  float novelty_mean = 0;  // the same over novelty_neighbours (DistanceToCategory)
};

enum class SearchIndex {
  kExact,     // every query is compared with every stored view
  kClusters,  // an inverted file (ClusterIndex) once the memory is large: approximate
};

const char* SearchIndexName(SearchIndex index);
std::optional<SearchIndex> ParseSearchIndex(std::string_view name);

struct SearchOptions {
  DescriptorPrecision precision = DescriptorPrecision::kFloat32;
  // Threads of one scan; 0 = one per hardware thread. A scan is split only when it is large
  // enough (kParallelScanValues) that starting threads costs far less than it saves.
  std::size_t threads = 1;
  // kClusters: BuildIndex() groups the views into about sqrt(views) lists (k-means under the
  // memory's distance) and a query scans the `index_probe` lists nearest to it. Below
  // kIndexMinDescriptors descriptors the scan stays exact (it takes a few ms there anyway).
  SearchIndex index = SearchIndex::kExact;
  std::size_t index_probe = 32;

  // OK when every field is in its range; else INVALID_ARGUMENT naming the setting (as orthonetd
  // calls it) and what it accepts.
  Status Validate() const;
};

class InstanceMemory {
 public:
  // Below this many stored values (descriptors x dimension, ~1.6k descriptors of 1280) a scan
  // stays on the caller's thread.
  static constexpr std::size_t kParallelScanValues = std::size_t{1} << 21;
  // The fewest stored descriptors (views x frames) for which SearchIndex::kClusters builds its
  // index.
  static constexpr std::size_t kIndexMinDescriptors = 20000;

  // `frames`: descriptors per stored view (StoredFrames: 1, or 4 for all sign choices). A view
  // is as near to a query as the nearest of its descriptors, and counts once in every vote.
  // `cue_dimension`: the last values of a descriptor that are an optional cue, compared only
  // where the query and the view both have one (Encoder::cue_dimension, DescriptorMatrix).
  InstanceMemory(std::size_t dimension, DistanceKind distance, SearchOptions options = {},
                 std::size_t frames = 1, std::size_t cue_dimension = 0);

  // Values of one descriptor: a query has this many, a stored view frames() times as many.
  std::size_t dimension() const { return dim_; }
  std::size_t frames() const { return frames_; }
  std::size_t cue_dimension() const { return matrix_.cue_dimension(); }
  DistanceKind distance_kind() const { return distance_; }
  std::size_t num_views() const { return view_ids_.size() / frames_; }
  std::size_t num_categories() const;
  const SearchOptions& search_options() const { return options_; }
  // 0 = one per hardware thread.
  void set_search_threads(std::size_t threads);
  // RAM held per stored view by the descriptors (the rest is a few ids and indices); twice the
  // matrix's row when the cluster index keeps its own contiguous copy.
  std::size_t descriptor_bytes_per_view() const {
    return matrix_.bytes_per_row() * frames_ * (index_ ? 2 : 1);
  }

  // With SearchIndex::kClusters and at least kIndexMinDescriptors descriptors: (re)learns the
  // cluster index from the views stored now (seconds to minutes: ~100 s at 1M views of 1280 values
  // on two cores). Views added later are filed under the nearest existing list. Returns whether an
  // index is in use.
  bool BuildIndex();
  // Lists of the cluster index in use (0: the scan is exact).
  std::size_t index_lists() const { return index_ ? index_->lists() : 0; }

  // Room for `views` views in total, so that loading a known count does not regrow the matrix.
  void Reserve(std::size_t views);
  // Adds a view. The descriptor must have frames() x dimension() floats (its frames one after the
  // other) and the id must be new. `object`: views of one physical object share a key (ObjectKey);
  // 0 = the view is an object of its own. The open set's calibration leaves a view's whole object
  // out, not only the view.
  void Add(std::uint64_t view_id, std::string_view category, std::span<const float> descriptor,
           std::uint64_t object = 0);
  bool HasView(std::uint64_t view_id) const { return row_of_view_.count(view_id) != 0; }
  // Removes one view; false if the id is unknown.
  bool RemoveView(std::uint64_t view_id);
  // Removes every view of a category; returns how many.
  std::size_t RemoveCategory(std::string_view category);
  // Moves every view of `from` to `to` (created if new, merged if it exists); returns how many.
  std::size_t RenameCategory(std::string_view from, std::string_view to);
  void Clear();

  // Number of views per category.
  std::size_t CategoryViews(std::string_view category) const;
  // Number of objects per category: its views of object 0 count one each, the others one per key.
  std::size_t CategoryObjects(std::string_view category) const;
  // The categories that hold views, in the order they were first taught.
  std::vector<std::string> CategoryNames() const;
  // Leave-one-object-out within a category: for up to `sample` of its views (spread evenly over
  // them), the distances from the view (its own frame) to its `neighbours` nearest views of the
  // category's other objects (each at its nearest frame), ascending; fewer when the category has
  // fewer. A sampled view with no other object's view to compare gives no row; empty for a
  // category of fewer than two views. O(sample x category rows x dim).
  std::vector<std::vector<float>> LeaveOneOutDistances(std::string_view category,
                                                       std::size_t sample,
                                                       std::size_t neighbours = 1) const;
  // The mean distance from a query to the category's `neighbours` nearest views (each at its
  // nearest frame; all but the farthest when it has `neighbours` or fewer, the one when it has
  // one); +infinity for an unknown category.
  float DistanceToCategory(std::span<const float> query, std::string_view category,
                           std::size_t neighbours) const;

  // The k nearest stored views (any category), nearest first.
  std::vector<Neighbour> Nearest(std::span<const float> query, std::size_t k) const;

  // Nearest-neighbour classification. unknown_distance <= 0 disables the unknown answer; it is
  // compared with the winner's nearest view. neighbours = 1 is the paper's rule (the nearest view
  // decides, under either rule). With k > 1 and kMajority the k nearest views vote (ties: smaller
  // summed distance); with kLocalMean the category whose own k nearest views are nearest on
  // average wins, candidates are ranked by that mean and the confidence compares the two best
  // means. Each candidate is reported with its own nearest view.
  Classification Classify(std::span<const float> query, std::size_t top_k, float unknown_distance,
                          std::size_t neighbours = 1, VoteRule rule = VoteRule::kMajority) const;

  // Every category that holds views, scored from one scan: its nearest view and the local means
  // over its rank_neighbours and novelty_neighbours nearest views. What a track keeps of each of
  // its views (track_fusion.h). In the order the categories were first taught.
  std::vector<CategoryScore> ScoreCategories(std::span<const float> query,
                                             std::size_t rank_neighbours,
                                             std::size_t novelty_neighbours) const;

 private:
  std::size_t dim_;
  std::size_t frames_;
  DistanceKind distance_;
  SearchOptions options_;
  // One row per descriptor: a view's frames_ rows are adjacent, its first row a multiple of
  // frames_.
  DescriptorMatrix matrix_;                   // rows x dim_, row major
  std::vector<std::uint64_t> view_ids_;       // row -> view id
  std::vector<std::uint32_t> row_category_;   // row -> category index
  std::vector<std::uint64_t> row_object_;     // row -> object key (0: the view alone)
  std::vector<std::string> category_names_;   // index -> name (kept when emptied)
  std::vector<std::size_t> category_counts_;  // views
  std::unordered_map<std::string, std::uint32_t> category_index_;
  std::unordered_map<std::uint64_t, std::size_t> row_of_view_;  // view id -> its first row

  // First rows of the category's views, in row order.
  std::vector<std::size_t> CategoryFirstRows(std::uint32_t category) const;
  // The `k` smallest view distances (each view at its nearest frame), ascending, from the query
  // to the views starting at `firsts`, leaving out the view starting at `skip` and, unless 0, the
  // views of object `skip_object`.
  std::vector<float> NearestViewDistances(std::span<const float> query,
                                          const std::vector<std::size_t>& firsts, std::size_t skip,
                                          std::size_t k, std::uint64_t skip_object = 0) const;
  // Removes the view whose first row is `first`; the last view's rows take its place.
  void RemoveViewAt(std::size_t first);
  // Distance from the query to every stored descriptor, by row.
  std::vector<float> ScanDistances(std::span<const float> query) const;
  // Calls fn(row, distance) for the descriptors the search compares: all of them, or those of
  // the probed lists when the cluster index is in use. Finite distances only: a NaN (a view or
  // query that is not a number) has no rank, and every caller sorts what it gets.
  template <typename Fn>
  void VisitDistances(std::span<const float> query, Fn&& fn) const;
  // Calls fn(first row, distance) once for each view the search compares, with the distance of
  // its nearest descriptor (views with no finite one are left out).
  template <typename Fn>
  void VisitViewDistances(std::span<const float> query, Fn&& fn) const;

  std::unique_ptr<ClusterIndex> index_;  // null: exact scan
};

}  // namespace orthonet
