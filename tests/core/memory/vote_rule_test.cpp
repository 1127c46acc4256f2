// The local-mean score keeps each category's k smallest distances whatever the order they come in,
// and leaves the farthest out of a category of k views or fewer.
#include <gtest/gtest.h>

#include <cmath>

#include "orthonet/core/memory/vote_rule.h"

namespace orthonet {
namespace {

TEST(LocalMeanScores, KeepsTheKSmallestOfEachCategoryInAnyOrder) {
  LocalMeanScores s(3, 2);
  for (float d : {5.0f, 1.0f, 4.0f, 2.0f, 3.0f}) s.Add(d, 0);
  s.Add(7.0f, 1);  // one view: its distance
  EXPECT_FLOAT_EQ(s.Score(0), 1.5f);
  EXPECT_FLOAT_EQ(s.Score(1), 7.0f);
  EXPECT_TRUE(std::isinf(s.Score(2)));
  s.Add(9.0f, 2);  // k views: all but the farthest
  s.Add(8.0f, 2);
  EXPECT_FLOAT_EQ(s.Score(2), 8.0f);
  s.Add(0.5f, 0);
  EXPECT_FLOAT_EQ(s.Score(0), 0.75f);
  s.Add(1.0f, 0);  // equal to the kept second: nothing changes
  EXPECT_FLOAT_EQ(s.Score(0), 0.75f);
}

TEST(VoteRule, NamesRoundTripAndUnknownNamesAreRefusedWithTheChoices) {
  for (VoteRule r : {VoteRule::kMajority, VoteRule::kLocalMean}) {
    StatusOr<VoteRule> back = ParseVoteRule(VoteRuleName(r));
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(*back, r);
  }
  StatusOr<VoteRule> bad = ParseVoteRule("mean");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("majority, local-mean"), std::string::npos);
}

}  // namespace
}  // namespace orthonet
