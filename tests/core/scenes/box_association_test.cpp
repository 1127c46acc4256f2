// AssociateBoxes: boxes that moved a little keep their followed box whatever their order, a box
// too far is a new object, and the assignment is optimal where the greedy nearest pair is not.
#include "orthonet/core/scenes/box_association.h"

#include <gtest/gtest.h>

namespace orthonet {
namespace {

WorldBox At(float x, float diagonal = 0.2f) { return {Eigen::Vector3f(x, 0, 0), diagonal}; }

TEST(BoxAssociation, MovedBoxesKeepTheirObjectInAnyOrderAndFarOnesAreNew) {
  const std::vector<WorldBox> followed = {At(0), At(1), At(2)};
  const std::vector<WorldBox> frame = {At(2.03f), At(0.02f), At(5)};
  const auto match = AssociateBoxes(followed, frame);
  ASSERT_EQ(match.size(), 3u);
  EXPECT_EQ(match[0], 2u);
  EXPECT_EQ(match[1], 0u);
  EXPECT_FALSE(match[2].has_value());
  EXPECT_TRUE(AssociateBoxes({}, frame)[0] == std::nullopt);
  EXPECT_TRUE(AssociateBoxes(followed, {}).empty());
}

TEST(BoxAssociation, TheAssignmentIsOptimalWhereTheNearestPairFirstIsNot) {
  // Greedy would pair the middle box with B (0.9 apart) and leave Y without a partner; the
  // optimal assignment pairs it with A (1.1) so that Y continues B (1.1).
  const std::vector<WorldBox> followed = {At(0, 4), At(2, 4)};
  const std::vector<WorldBox> frame = {At(1.1f, 4), At(3.1f, 4)};
  const auto match = AssociateBoxes(followed, frame);
  EXPECT_EQ(match[0], 0u);
  EXPECT_EQ(match[1], 1u);
}

TEST(BoxAssociation, ABoxNeverContinuesTwoObjects) {
  const std::vector<WorldBox> followed = {At(0)};
  const auto match = AssociateBoxes(followed, std::vector<WorldBox>{At(0.01f), At(-0.01f)});
  EXPECT_EQ(match[0].has_value() + match[1].has_value(), 1);
}

}  // namespace
}  // namespace orthonet
