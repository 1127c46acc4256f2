// How the nearest stored views decide a category when more than one of them counts.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "orthonet/core/status.h"

namespace orthonet {

enum class VoteRule {
  // The k nearest views vote, one vote each; ties go to the smaller summed distance. k = 1 is the
  // paper's nearest-view rule.
  kMajority,
  // Local mean (Mitani & Hamamoto 2006): each category is scored by the mean distance of its own
  // k nearest views and the smallest score wins. A category of k views or fewer is scored by all
  // but its farthest (its nearest alone with one or two): the mean of all of a few taught objects
  // ranks by the outlier among them (measured at 3 per category: docs/results/sensor_views.md).
  // Unlike a
  // majority, a category with a few very close views is not outvoted by a crowded neighbour
  // category; ModelNet10 results in docs/results/modelnet10.md.
  kLocalMean,
};

// How many nearest stored views decide a category, and how (InstanceMemory::Classify's
// neighbours and rule). The default is the paper's: the nearest view alone.
struct NeighbourRule {
  // Most neighbours a rule may count: a scan keeps k distances per category (LocalMeanScores),
  // so an unbounded k cost gigabytes per query at a thousand categories.
  static constexpr std::uint32_t kMaxNeighbours = 1024;
  std::size_t neighbours = 1;
  VoteRule vote = VoteRule::kMajority;
};

const char* VoteRuleName(VoteRule rule);
StatusOr<VoteRule> ParseVoteRule(const std::string& name);

// How many of a category's nearest views its local mean of k averages, for a category of `views`:
// k, or all but the farthest when it has k or fewer (the nearest alone for one or two).
std::size_t LocalMeanCount(std::size_t views, std::size_t k);

// Streaming local-mean score: offered (distance, category) pairs in any order, it keeps the k
// smallest distances of each category. Memory is categories x k floats.
class LocalMeanScores {
 public:
  LocalMeanScores(std::size_t categories, std::size_t k);
  void Add(float distance, std::uint32_t category);
  // Mean of the category's k smallest distances; of all but its largest when it was offered k
  // or fewer (the smallest alone for one or two); +infinity if it was never offered.
  float Score(std::uint32_t category) const;
  std::size_t categories() const { return counts_.size(); }

 private:
  std::size_t k_;
  std::vector<float> kept_;             // categories x k, each row sorted ascending
  std::vector<std::uint32_t> counts_;   // kept per category (<= k)
  std::vector<std::uint32_t> offered_;  // offered per category
};

}  // namespace orthonet
