#include "orthonet/core/memory/vote_rule.h"

#include <algorithm>
#include <limits>

namespace orthonet {

const char* VoteRuleName(VoteRule rule) {
  return rule == VoteRule::kLocalMean ? "local-mean" : "majority";
}

StatusOr<VoteRule> ParseVoteRule(const std::string& name) {
  for (VoteRule rule : {VoteRule::kMajority, VoteRule::kLocalMean}) {
    if (name == VoteRuleName(rule)) return rule;
  }
  return InvalidArgument("unknown vote rule '" + name + "' (majority, local-mean)");
}

std::size_t LocalMeanCount(std::size_t views, std::size_t k) {
  if (views > k) return k;
  return views > 1 ? views - 1 : views;
}

LocalMeanScores::LocalMeanScores(std::size_t categories, std::size_t k)
    : k_(std::max<std::size_t>(k, 1)),
      kept_(categories * k_),
      counts_(categories, 0),
      offered_(categories, 0) {}

void LocalMeanScores::Add(float distance, std::uint32_t category) {
  ++offered_[category];
  float* row = kept_.data() + static_cast<std::size_t>(category) * k_;
  std::uint32_t& n = counts_[category];
  if (n == k_) {
    if (!(distance < row[k_ - 1])) return;  // most offers end here once k are kept
    --n;
  }
  // Insertion into the sorted row (k is small).
  std::size_t i = n++;
  for (; i > 0 && row[i - 1] > distance; --i) row[i] = row[i - 1];
  row[i] = distance;
}

float LocalMeanScores::Score(std::uint32_t category) const {
  const std::uint32_t offered = offered_[category];
  if (offered == 0) return std::numeric_limits<float>::infinity();
  const auto n = static_cast<std::uint32_t>(LocalMeanCount(offered, k_));
  const float* row = kept_.data() + static_cast<std::size_t>(category) * k_;
  double sum = 0;
  for (std::uint32_t i = 0; i < n; ++i) sum += row[i];
  return static_cast<float>(sum / n);
}

}  // namespace orthonet
