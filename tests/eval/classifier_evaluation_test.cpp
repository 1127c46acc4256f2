// The offline protocol's trained classifier (tools/eval/classifier_evaluation.h) on descriptors
// made up so that the answer is known: what --mlp-query-frames changes, and what it does not.
#include "classifier_evaluation.h"

#include <gtest/gtest.h>

#include <random>

namespace orthonet {
namespace {

using Frames = std::vector<std::vector<float>>;

// Category 0 lies near (2, 0.5), category 1 near (0.5, 2); `misleading` puts an object's own
// frame (its first) on the other category's side, as an ambiguous axis can, while its three other
// frames stay on its own.
Frames Object(int category, bool misleading, std::mt19937& rng) {
  std::normal_distribution<float> noise(0, 0.1f);
  auto at = [&](int c) {
    return std::vector<float>{(c == 0 ? 2.0f : 0.5f) + noise(rng),
                              (c == 0 ? 0.5f : 2.0f) + noise(rng)};
  };
  Frames frames{at(misleading ? 1 - category : category)};
  for (int f = 0; f < 3; ++f) frames.push_back(at(category));
  return frames;
}

struct Split {
  std::vector<Frames> train, test;
  std::vector<int> train_truth, test_truth;
};

Split MakeSplit() {
  std::mt19937 rng(7);
  Split s;
  for (int i = 0; i < 40; ++i) {
    s.train.push_back(Object(i % 2, false, rng));
    s.train_truth.push_back(i % 2);
  }
  // 10 test objects of each category, the first 4 of each misled by their own frame.
  for (int i = 0; i < 20; ++i) {
    s.test.push_back(Object(i % 2, i < 8, rng));
    s.test_truth.push_back(i % 2);
  }
  return s;
}

ClassifierEvaluation Linear(bool query_frames) {
  ClassifierEvaluation e;
  e.network.hidden.clear();
  e.network.epochs = 30;
  e.network.batch_size = 8;
  e.query_frames = query_frames;
  return e;
}

TEST(ClassifierEvaluation, AQueryScoredOverAllItsFramesIsNotMisledByItsOwnFrame) {
  const Split s = MakeSplit();
  const std::vector<std::string> categories{"a", "b"};
  auto own = EvaluateClassifier(s.train, s.train_truth, s.test, s.test_truth, categories,
                                Linear(false), false);
  auto all = EvaluateClassifier(s.train, s.train_truth, s.test, s.test_truth, categories,
                                Linear(true), false);
  ASSERT_TRUE(own.ok()) << own.status().message();
  ASSERT_TRUE(all.ok()) << all.status().message();
  EXPECT_EQ(own->scored, 20u);
  EXPECT_EQ(all->scored, 20u);
  // In its own frame, each misled object is answered as the other category.
  EXPECT_EQ(own->correct, 12u);
  EXPECT_EQ(own->confusion[0][1], 4);
  EXPECT_EQ(own->confusion[1][0], 4);
  // The mean over its four frames (one misleading, three not) answers every one right.
  EXPECT_EQ(all->correct, 20u);
  EXPECT_DOUBLE_EQ(all->aia, 1.0);
  // The same network either way: averaging changes how it is asked, not what was trained.
  EXPECT_EQ(own->rows, all->rows);
  EXPECT_FLOAT_EQ(own->final_loss, all->final_loss);
}

TEST(ClassifierEvaluation, ValidationScoresHeldOutTrainObjectsOverTheirFramesToo) {
  Split s = MakeSplit();
  // Mislead the own frame of every fifth train object of each category: those are held out.
  std::mt19937 rng(11);
  for (std::size_t i = 0; i < s.train.size(); ++i) {
    if ((i / 2) % 5 == 0) s.train[i] = Object(s.train_truth[i], true, rng);
  }
  ClassifierEvaluation own = Linear(false), all = Linear(true);
  own.validation = all.validation = 0.2;
  const std::vector<std::string> categories{"a", "b"};
  auto a = EvaluateClassifier(s.train, s.train_truth, {}, {}, categories, own, false);
  auto b = EvaluateClassifier(s.train, s.train_truth, {}, {}, categories, all, false);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->scored_on, "validation");
  EXPECT_EQ(a->scored, 8u);
  EXPECT_EQ(a->correct, 0u);
  EXPECT_EQ(b->correct, 8u);
}

}  // namespace
}  // namespace orthonet
