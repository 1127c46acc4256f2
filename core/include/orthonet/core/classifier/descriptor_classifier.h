// DescriptorClassifier: the paper's trained alternative to the instance memory (section V-B), a
// small fully connected network over OrthographicNet descriptors: ReLU layers with dropout
// between them and before the softmax, trained by SGD with momentum on categorical cross
// entropy. Training is deterministic for a seed and a thread count. libtorch is the
// implementation (chosen by measurement: docs/results/trained_classifier.md), in a module loaded
// on first use: a process that never trains or reads a classifier does not load libtorch.
// FAILED_PRECONDITION from Train or Deserialize when the module cannot be loaded.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "orthonet/core/status.h"

namespace orthonet {

struct ClassifierOptions {
  // Hidden layer widths, input side first (the paper: 1,024, 512, 256, 128). Empty: a linear
  // softmax.
  std::vector<std::size_t> hidden = {1024, 512, 256, 128};
  float dropout = 0.3f;
  std::size_t epochs = 200;
  // Learning rate at the first epoch; epoch e uses learning_rate / (1 + decay * e / epochs).
  float learning_rate = 0.01f;
  float decay = 10.0f;
  float momentum = 0.9f;
  std::size_t batch_size = 32;
  std::uint64_t seed = 1;
  // Threads of the matrix products (training and prediction of this process).
  unsigned threads = 1;
  // 0: the descriptor is the network's input as it is. Otherwise the descriptor is `max_pool`
  // floats per view, and its views are max-pooled into one block first (the paper's pooling
  // over a concatenated descriptor).
  std::size_t max_pool = 0;

  // OK when every field is in its range; else INVALID_ARGUMENT naming the setting (as orthonetd
  // calls it) and what it accepts.
  Status Validate() const;
};

struct TrainingProgress {
  std::size_t epoch = 0;  // epochs done
  std::size_t epochs = 0;
  float loss = 0;            // mean cross entropy over the last epoch
  float train_accuracy = 0;  // of the last epoch's batches, dropout on
};

class ClassifierModel;

class DescriptorClassifier {
 public:
  ~DescriptorClassifier();
  DescriptorClassifier(DescriptorClassifier&&) noexcept;
  DescriptorClassifier& operator=(DescriptorClassifier&&) noexcept;

  // Trains on rows of `rows` (row-major, rows.size() / labels.size() floats each) with labels in
  // [0, classes). `progress` is called after every epoch; returning false stops the training
  // (CANCELLED). INVALID_ARGUMENT for inconsistent shapes or fewer than two classes.
  static StatusOr<DescriptorClassifier> Train(
      std::span<const float> rows, std::span<const int> labels, std::size_t classes,
      const ClassifierOptions& options,
      const std::function<bool(const TrainingProgress&)>& progress = {});

  // Class probabilities (softmax) of one descriptor; INVALID_ARGUMENT if its size is not
  // input_size().
  StatusOr<std::vector<float>> Predict(std::span<const float> descriptor) const;
  // Probabilities of `count` descriptors at once (row-major).
  StatusOr<std::vector<float>> PredictBatch(std::span<const float> rows, std::size_t count) const;

  std::size_t input_size() const;
  std::size_t classes() const;
  const ClassifierOptions& options() const;

  // The weights and the input standardisation, in a versioned binary form (not libtorch's),
  // and back. Deserialize refuses a truncated or foreign blob with INVALID_ARGUMENT.
  std::string Serialize() const;
  static StatusOr<DescriptorClassifier> Deserialize(std::string_view bytes, unsigned threads = 1);

 private:
  explicit DescriptorClassifier(std::unique_ptr<ClassifierModel> model);
  std::unique_ptr<ClassifierModel> model_;
};

// The path of the libtorch module once a classifier was trained or read, else empty.
std::string ClassifierModulePath();

}  // namespace orthonet
