// The scene segmentation on real Kinect frames: mOSD's 45 labelled tabletop scenes, scored object
// by object against their merged labels (docs/results/scenes.md has the measured table), and the
// scoring itself on hand-made segments.
#include <gtest/gtest.h>

#include <map>

#include "labelled_scene.h"
#include "orthonet/core/scenes/scene_segmentation.h"
#include "shared_data.h"

namespace orthonet {
namespace {

TEST(ScoreSegmentation, CountsMatchesSplitsAndMerges) {
  // Three true objects of 10 points each.
  const std::vector<std::vector<std::uint32_t>> truth = {{0, 1, 2, 3, 4, 5, 6, 7, 8, 9},
                                                         {10, 11, 12, 13, 14, 15, 16, 17, 18, 19},
                                                         {20, 21, 22, 23, 24, 25, 26, 27, 28, 29}};
  // The first found whole but for one point, the second split in halves, the third not found,
  // and a segment of nothing.
  const std::vector<std::vector<std::uint32_t>> found = {
      {0, 1, 2, 3, 4, 5, 6, 7, 8}, {10, 11, 12, 13, 14}, {15, 16, 17, 18, 19}, {40, 41, 42}};
  SegmentationScore s = ScoreSegmentation(truth, found);
  EXPECT_EQ(s.truth, 3u);
  EXPECT_EQ(s.found, 4u);
  // IoU 0.9; the halves have IoU 0.5 each (>= 0.5 matches): the first of them is the match.
  EXPECT_EQ(s.matched, 2u);
  EXPECT_EQ(s.match[0], 0);
  EXPECT_EQ(s.match[1], 1);
  EXPECT_EQ(s.match[2], -1);
  EXPECT_EQ(s.over, 1u);
  EXPECT_EQ(s.under, 0u);
  const std::vector<std::vector<std::uint32_t>> merged = {
      {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19}};
  s = ScoreSegmentation(truth, merged);
  EXPECT_EQ(s.matched, 1u);  // IoU 0.5 with each, one to one: only the first matches
  EXPECT_EQ(s.under, 1u);
}

TEST(SceneSegmentationAccuracy, MosdObjectsAreFoundOneByOne) {
  SegmentationScore total;
  std::map<std::string, SegmentationScore> by_type;
  for (int n = 0; n < 45; ++n) {
    StatusOr<LabelledScene> scene = LoadMosdScene(
        testing::SharedPath("datasets/mosd/learn/learn" + std::to_string(n) + ".pcd"), n);
    ASSERT_TRUE(scene.ok()) << scene.status().message();
    StatusOr<SceneSegmentation> s = SegmentScene(scene->cloud, SceneOptions{});
    ASSERT_TRUE(s.ok()) << "learn" << n << ": " << s.status().message();
    std::vector<std::vector<std::uint32_t>> found;
    for (const SceneObject& o : s->objects) found.push_back(o.indices);
    const SegmentationScore score = ScoreSegmentation(GroundTruthObjects(*scene), found);
    total.Add(score);
    by_type[scene->type].Add(score);
  }
  // Measured (docs/results/scenes.md): precision 0.947, recall 0.955 over the 45 scenes; boxes
  // and occluded objects all found. Floors a little below, so that a regression fails.
  EXPECT_EQ(total.truth, 112u);
  EXPECT_GE(static_cast<double>(total.matched) / static_cast<double>(total.found), 0.92);
  EXPECT_GE(static_cast<double>(total.matched) / static_cast<double>(total.truth), 0.92);
  EXPECT_EQ(by_type["boxes"].matched, by_type["boxes"].truth);
  EXPECT_GE(by_type["cylinders"].matched, 35u);
  EXPECT_GE(by_type["stacked"].matched, 15u);
}

}  // namespace
}  // namespace orthonet
