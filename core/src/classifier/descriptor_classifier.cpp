// DescriptorClassifier's front end: it checks what it is given, then hands the work to the
// backend module (classifier_backend.h), loaded on first use (classifier_module.h).
#include "orthonet/core/classifier/descriptor_classifier.h"

#include <cmath>

#include "classifier_backend.h"
#include "classifier_module.h"
#include "orthonet/core/status_macros.h"

namespace orthonet {

Status ClassifierOptions::Validate() const {
  const ClassifierOptions& o = *this;
  for (std::size_t h : o.hidden) {
    if (h == 0 || h > 16384) return InvalidArgument("hidden layer widths must be 1 to 16384");
  }
  if (o.hidden.size() > 8) return InvalidArgument("at most 8 hidden layers");
  if (!(o.dropout >= 0 && o.dropout < 1)) return InvalidArgument("dropout must be in [0, 1)");
  if (o.epochs == 0 || o.epochs > 10000) return InvalidArgument("epochs must be 1 to 10000");
  if (!(o.learning_rate > 0 && o.learning_rate <= 10)) {
    return InvalidArgument("learning_rate must be in (0, 10]");
  }
  if (!(o.decay >= 0 && o.decay <= 1000)) return InvalidArgument("decay must be in [0, 1000]");
  if (!(o.momentum >= 0 && o.momentum < 1)) return InvalidArgument("momentum must be in [0, 1)");
  if (o.batch_size == 0 || o.batch_size > 65536) {
    return InvalidArgument("batch_size must be 1 to 65536");
  }
  if (o.threads == 0 || o.threads > 256) return InvalidArgument("threads must be 1 to 256");
  return Status::Ok();
}

DescriptorClassifier::DescriptorClassifier(std::unique_ptr<ClassifierModel> model)
    : model_(std::move(model)) {}
DescriptorClassifier::~DescriptorClassifier() = default;
DescriptorClassifier::DescriptorClassifier(DescriptorClassifier&&) noexcept = default;
DescriptorClassifier& DescriptorClassifier::operator=(DescriptorClassifier&&) noexcept = default;

std::size_t DescriptorClassifier::input_size() const { return model_->input_size(); }
std::size_t DescriptorClassifier::classes() const { return model_->classes(); }
const ClassifierOptions& DescriptorClassifier::options() const { return model_->options(); }
std::string DescriptorClassifier::Serialize() const { return model_->Serialize(); }

StatusOr<DescriptorClassifier> DescriptorClassifier::Train(
    std::span<const float> rows, std::span<const int> labels, std::size_t classes,
    const ClassifierOptions& options,
    const std::function<bool(const TrainingProgress&)>& progress) {
  if (Status s = options.Validate(); !s.ok()) return s;
  const std::size_t n = labels.size();
  if (n == 0 || rows.empty() || rows.size() % n != 0) {
    return InvalidArgument("training needs rows of equal size, one per label");
  }
  if (classes < 2) return InvalidArgument("training needs at least two categories");
  for (int label : labels) {
    if (label < 0 || static_cast<std::size_t>(label) >= classes) {
      return InvalidArgument("a label is outside [0, classes)");
    }
  }
  const std::size_t input = rows.size() / n;
  if (options.max_pool != 0 && input % options.max_pool != 0) {
    return InvalidArgument("descriptor size " + std::to_string(input) +
                           " is not a multiple of max_pool " + std::to_string(options.max_pool));
  }
  for (float v : rows) {
    if (!std::isfinite(v)) return InvalidArgument("a training descriptor is not finite");
  }

  ORTHONET_ASSIGN_OR_RETURN(const ClassifierBackend* backend, LoadClassifierBackend());
  ORTHONET_ASSIGN_OR_RETURN(std::unique_ptr<ClassifierModel> model,
                            backend->train(rows, labels, classes, options, progress));
  return DescriptorClassifier(std::move(model));
}

StatusOr<DescriptorClassifier> DescriptorClassifier::Deserialize(std::string_view bytes,
                                                                 unsigned threads) {
  ORTHONET_ASSIGN_OR_RETURN(const ClassifierBackend* backend, LoadClassifierBackend());
  ORTHONET_ASSIGN_OR_RETURN(std::unique_ptr<ClassifierModel> model,
                            backend->deserialize(bytes, threads));
  return DescriptorClassifier(std::move(model));
}

StatusOr<std::vector<float>> DescriptorClassifier::PredictBatch(std::span<const float> rows,
                                                                std::size_t count) const {
  if (rows.size() != count * model_->input_size()) {
    return InvalidArgument("a descriptor of " + std::to_string(model_->input_size()) +
                           " values is expected");
  }
  return model_->PredictBatch(rows, count);
}

std::string ClassifierModulePath() { return LoadedModulePath(); }

StatusOr<std::vector<float>> DescriptorClassifier::Predict(std::span<const float> d) const {
  return PredictBatch(d, 1);
}

}  // namespace orthonet
