// The seam between DescriptorClassifier and the library that trains and runs the network: a
// trained model, and the two entry points of a backend module. The libtorch backend
// (torch_classifier.cpp) is a module loaded on first use (classifier_module.cpp), so that a
// process that never trains or loads a head does not pay libtorch's load time and memory.
#pragma once

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "orthonet/core/classifier/descriptor_classifier.h"

namespace orthonet {

class ClassifierModel {
 public:
  virtual ~ClassifierModel() = default;
  virtual StatusOr<std::vector<float>> PredictBatch(std::span<const float> rows,
                                                    std::size_t count) const = 0;
  virtual std::string Serialize() const = 0;
  virtual std::size_t input_size() const = 0;
  virtual std::size_t classes() const = 0;
  virtual const ClassifierOptions& options() const = 0;
};

// What a backend module exports, as `orthonet_classifier_backend_v1` (kBackendSymbol).
struct ClassifierBackend {
  // Arguments checked by the caller (shapes, labels, options).
  StatusOr<std::unique_ptr<ClassifierModel>> (*train)(
      std::span<const float> rows, std::span<const int> labels, std::size_t classes,
      const ClassifierOptions& options,
      const std::function<bool(const TrainingProgress&)>& progress);
  StatusOr<std::unique_ptr<ClassifierModel>> (*deserialize)(std::string_view bytes,
                                                            unsigned threads);
};
inline constexpr const char* kBackendSymbol = "orthonet_classifier_backend_v1";

}  // namespace orthonet
