#include "classifier_evaluation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>

namespace orthonet {

StatusOr<ClassifierScore> EvaluateClassifier(
    const std::vector<std::vector<std::vector<float>>>& train_frames,
    const std::vector<int>& train_truth,
    const std::vector<std::vector<std::vector<float>>>& test_frames,
    const std::vector<int>& test_truth, const std::vector<std::string>& categories,
    const ClassifierEvaluation& options, bool progress) {
  const std::size_t nc = categories.size();
  // Held out for validation: every `every`-th encoded train object of its category.
  const std::size_t every =
      options.validation > 0 ? std::max<std::size_t>(2, std::lround(1.0 / options.validation)) : 0;
  std::vector<std::size_t> seen(nc, 0);
  std::vector<float> rows;
  std::vector<int> labels;
  std::vector<const std::vector<std::vector<float>>*> queries;  // each query's frames
  std::vector<int> truth;
  for (std::size_t i = 0; i < train_frames.size(); ++i) {
    if (train_truth[i] < 0 || train_frames[i].empty()) continue;
    const auto t = static_cast<std::size_t>(train_truth[i]);
    if (every && seen[t]++ % every == 0) {
      queries.push_back(&train_frames[i]);  // scored as a query is
      truth.push_back(train_truth[i]);
      continue;
    }
    const std::size_t frames = options.all_frames ? train_frames[i].size() : 1;
    for (std::size_t f = 0; f < frames; ++f) {
      rows.insert(rows.end(), train_frames[i][f].begin(), train_frames[i][f].end());
      labels.push_back(train_truth[i]);
    }
  }
  if (!every) {
    for (std::size_t i = 0; i < test_frames.size(); ++i) {
      if (test_truth[i] < 0 || test_frames[i].empty()) continue;
      queries.push_back(&test_frames[i]);
      truth.push_back(test_truth[i]);
    }
  }
  ClassifierScore score;
  score.scored_on = every ? "validation" : "test";
  score.rows = labels.size();

  const auto t0 = std::chrono::steady_clock::now();
  auto last = t0;
  auto trained = DescriptorClassifier::Train(
      rows, labels, nc, options.network, [&](const TrainingProgress& p) {
        score.final_loss = p.loss;
        score.final_train_accuracy = p.train_accuracy;
        const auto now = std::chrono::steady_clock::now();
        if (progress && (now - last > std::chrono::seconds(10) || p.epoch == p.epochs)) {
          last = now;
          std::cerr << "classifier: epoch " << p.epoch << "/" << p.epochs << ", loss " << p.loss
                    << ", train accuracy " << p.train_accuracy << ", "
                    << std::chrono::duration<double>(now - t0).count() << " s\n";
        }
        return true;
      });
  if (!trained.ok()) return trained.status();
  score.train_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::vector<int> total(nc, 0), right(nc, 0);
  score.confusion.assign(nc, std::vector<int>(nc, 0));
  double predict_ms = 0;
  for (std::size_t q = 0; q < queries.size(); ++q) {
    const auto p0 = std::chrono::steady_clock::now();
    const std::vector<std::vector<float>>& frames = *queries[q];
    const std::size_t used = options.query_frames ? frames.size() : 1;
    std::vector<float> mean(nc, 0.0f);
    for (std::size_t f = 0; f < used; ++f) {
      auto p = trained->Predict(frames[f]);
      if (!p.ok()) return p.status();
      for (std::size_t c = 0; c < nc; ++c) mean[c] += (*p)[c] / static_cast<float>(used);
    }
    predict_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - p0).count();
    const int predicted =
        static_cast<int>(std::max_element(mean.begin(), mean.end()) - mean.begin());
    const int t = truth[q];
    ++total[t];
    ++score.confusion[t][predicted];
    ++score.scored;
    if (predicted == t) {
      ++right[t];
      ++score.correct;
    }
  }
  score.predict_ms = queries.empty() ? 0 : predict_ms / static_cast<double>(queries.size());
  score.aia = score.scored ? static_cast<double>(score.correct) / score.scored : 0;
  double sum = 0;
  int classes = 0;
  for (std::size_t t = 0; t < nc; ++t) {
    if (total[t] == 0) continue;
    const double a = static_cast<double>(right[t]) / total[t];
    score.per_class[categories[t]] = a;
    sum += a;
    ++classes;
  }
  score.aca = classes ? sum / classes : 0;
  return score;
}

}  // namespace orthonet
