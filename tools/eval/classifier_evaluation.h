// The offline protocol with the paper's trained classifier (section V-B) in place of the nearest
// neighbours: a DescriptorClassifier is trained on the train split's pooled descriptors and
// scores the test split, or, with a validation fraction, scores train objects it was not
// trained on (to choose settings without looking at test).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "orthonet/core/classifier/descriptor_classifier.h"

namespace orthonet {

struct ClassifierEvaluation {
  ClassifierOptions network;
  // Train on every stored frame of an augmented train object (its four sign choices), not only
  // its own frame.
  bool all_frames = false;
  // Score a query by the mean of the network's probabilities over every frame it has (its own
  // and the variants an augmented memory stores: sign choices, or an upright frame's quarter
  // turns), not by its own frame alone: the answer no longer depends on which way the frame's
  // ambiguous axes happened to point. Costs one CNN pass per frame of each query.
  bool query_frames = false;
  // 0: train on all train objects, score test. Otherwise every round(1 / validation)-th train
  // object of each category is held out, the rest train, and the held-out ones are scored.
  double validation = 0;
};

struct ClassifierScore {
  std::string scored_on;  // "test" or "validation"
  std::size_t rows = 0;   // training rows (objects x frames)
  std::size_t scored = 0, correct = 0;
  double aia = 0, aca = 0;
  std::map<std::string, double> per_class;
  std::vector<std::vector<int>> confusion;  // [true][predicted]
  double train_seconds = 0;
  double predict_ms = 0;  // per scored object
  float final_loss = 0, final_train_accuracy = 0;
};

// train_frames[i] / test_frames[i]: object i's descriptors, its own frame first (empty: not
// encoded); train_truth[i] / test_truth[i]: category index, -1 for an object not encoded.
StatusOr<ClassifierScore> EvaluateClassifier(
    const std::vector<std::vector<std::vector<float>>>& train_frames,
    const std::vector<int>& train_truth,
    const std::vector<std::vector<std::vector<float>>>& test_frames,
    const std::vector<int>& test_truth, const std::vector<std::string>& categories,
    const ClassifierEvaluation& options, bool progress);

}  // namespace orthonet
