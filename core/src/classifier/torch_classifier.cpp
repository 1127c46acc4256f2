// The libtorch backend of DescriptorClassifier, built as a module (classifier_backend.h).
#include <dlfcn.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>

#include "classifier_backend.h"

namespace orthonet {
namespace {

constexpr std::string_view kMagic = "orthonet-classifier 1\n";

// libtorch's thread count is one setting per process: every classifier sets its own before it
// computes, under this lock, so two classifiers of different thread counts do not race on it.
std::mutex& TorchMutex() {
  static std::mutex mu;
  return mu;
}

// Under TorchMutex. libtorch's count does not reach OpenBLAS, whose own pool (one thread per
// core) then runs every product: a daemon asked for one thread would train on all cores, and a
// one-row prediction waits for busy cores (11 ms instead of 1.7 ms for the paper's network on
// a loaded machine). So OpenBLAS is told too, when it is the BLAS loaded. Setting a count is not
// free; it changes only when classifiers differ.
void UseThreads(unsigned threads) {
  static const auto openblas_set_num_threads =
      reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  static int current = 0;
  if (current == static_cast<int>(threads)) return;
  current = static_cast<int>(threads);
  torch::set_num_threads(current);
  if (openblas_set_num_threads) openblas_set_num_threads(current);
}

// The descriptor as the network sees it: as it is, or its views max-pooled into one block.
std::vector<float> NetworkInput(std::span<const float> d, std::size_t max_pool) {
  if (max_pool == 0) return {d.begin(), d.end()};
  std::vector<float> out(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(max_pool));
  for (std::size_t v = max_pool; v < d.size(); v += max_pool) {
    for (std::size_t i = 0; i < max_pool; ++i) out[i] = std::max(out[i], d[v + i]);
  }
  return out;
}

torch::nn::Sequential MakeNetwork(std::size_t in, std::size_t classes, const ClassifierOptions& o) {
  torch::nn::Sequential net;
  auto width = static_cast<std::int64_t>(in);
  for (std::size_t h : o.hidden) {
    net->push_back(torch::nn::Linear(width, static_cast<std::int64_t>(h)));
    net->push_back(torch::nn::ReLU());
    net->push_back(torch::nn::Dropout(o.dropout));
    width = static_cast<std::int64_t>(h);
  }
  // With no hidden layer the paper's dropout before the softmax still applies to the input.
  if (o.hidden.empty()) net->push_back(torch::nn::Dropout(o.dropout));
  net->push_back(torch::nn::Linear(width, static_cast<std::int64_t>(classes)));
  return net;
}

// The linear layers' weights and biases in order: what Serialize writes.
std::vector<torch::Tensor> Weights(const torch::nn::Sequential& net) {
  std::vector<torch::Tensor> out;
  for (const auto& module : net->children()) {
    if (auto* linear = module->as<torch::nn::Linear>()) {
      out.push_back(linear->weight);
      out.push_back(linear->bias);
    }
  }
  return out;
}

class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}
  template <typename T>
  bool Read(T& v) {
    if (bytes_.size() - pos_ < sizeof(T)) return false;
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  bool ReadFloats(float* out, std::size_t n) {
    if ((bytes_.size() - pos_) / sizeof(float) < n) return false;
    std::memcpy(out, bytes_.data() + pos_, n * sizeof(float));
    pos_ += n * sizeof(float);
    return true;
  }
  bool Skip(std::string_view expected) {
    if (bytes_.substr(pos_, expected.size()) != expected) return false;
    pos_ += expected.size();
    return true;
  }
  bool done() const { return pos_ == bytes_.size(); }

 private:
  std::string_view bytes_;
  std::size_t pos_ = 0;
};

template <typename T>
void Write(std::string& out, T v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

struct TorchModel final : ClassifierModel {
  ClassifierOptions options_;
  std::size_t input_ = 0;   // descriptor size
  std::size_t network = 0;  // network input size (after max_pool)
  std::size_t classes_ = 0;
  torch::Tensor mean, scale;                   // input standardisation: (x - mean) * scale
  mutable torch::nn::Sequential net{nullptr};  // forward() is not const

  torch::Tensor Inputs(std::span<const float> rows, std::size_t count) const {
    torch::Tensor x =
        torch::empty({static_cast<std::int64_t>(count), static_cast<std::int64_t>(network)});
    for (std::size_t r = 0; r < count; ++r) {
      const std::vector<float> in =
          NetworkInput(rows.subspan(r * input_, input_), options_.max_pool);
      std::memcpy(x[static_cast<std::int64_t>(r)].data_ptr<float>(), in.data(),
                  network * sizeof(float));
    }
    return x;
  }

  StatusOr<std::vector<float>> PredictBatch(std::span<const float> rows,
                                            std::size_t count) const override;
  std::string Serialize() const override;
  std::size_t input_size() const override { return input_; }
  std::size_t classes() const override { return classes_; }
  const ClassifierOptions& options() const override { return options_; }
};

StatusOr<std::unique_ptr<ClassifierModel>> Train(
    std::span<const float> rows, std::span<const int> labels, std::size_t classes,
    const ClassifierOptions& options,
    const std::function<bool(const TrainingProgress&)>& progress) {
  const std::size_t n = labels.size();
  const std::size_t input = rows.size() / n;
  auto impl = std::make_unique<TorchModel>();
  impl->options_ = options;
  impl->input_ = input;
  impl->network = options.max_pool ? options.max_pool : input;
  impl->classes_ = classes;

  std::lock_guard lock(TorchMutex());
  UseThreads(options.threads);
  torch::manual_seed(options.seed);
  torch::Tensor x = impl->Inputs(rows, n);
  torch::Tensor y = torch::empty({static_cast<std::int64_t>(n)}, torch::kLong);
  for (std::size_t i = 0; i < n; ++i) y[static_cast<std::int64_t>(i)] = labels[i];
  // Standardised inputs: the CNN's features span very different ranges per channel.
  impl->mean = x.mean(0);
  impl->scale = 1.0 / (x.std(0) + 1e-3);
  x = (x - impl->mean) * impl->scale;

  impl->net = MakeNetwork(impl->network, classes, options);
  torch::optim::SGD sgd(impl->net->parameters(),
                        torch::optim::SGDOptions(options.learning_rate).momentum(options.momentum));
  const auto count = static_cast<std::int64_t>(n);
  const auto batch = static_cast<std::int64_t>(options.batch_size);
  for (std::size_t epoch = 0; epoch < options.epochs; ++epoch) {
    const double lr = options.learning_rate / (1.0 + options.decay * static_cast<double>(epoch) /
                                                         static_cast<double>(options.epochs));
    for (auto& group : sgd.param_groups()) {
      static_cast<torch::optim::SGDOptions&>(group.options()).lr(lr);
    }
    impl->net->train();
    const torch::Tensor order = torch::randperm(count);
    double loss_sum = 0;
    std::int64_t right = 0;
    for (std::int64_t b = 0; b < count; b += batch) {
      const torch::Tensor idx = order.slice(0, b, std::min(count, b + batch));
      sgd.zero_grad();
      const torch::Tensor logits = impl->net->forward(x.index_select(0, idx));
      const torch::Tensor truth = y.index_select(0, idx);
      torch::Tensor loss = torch::nn::functional::cross_entropy(logits, truth);
      loss.backward();
      sgd.step();
      loss_sum += loss.item<double>() * static_cast<double>(idx.size(0));
      right += logits.argmax(1).eq(truth).sum().item<std::int64_t>();
    }
    const TrainingProgress p{epoch + 1, options.epochs,
                             static_cast<float>(loss_sum / static_cast<double>(count)),
                             static_cast<float>(right) / static_cast<float>(count)};
    if (!std::isfinite(p.loss)) {
      return FailedPrecondition("training diverged at epoch " + std::to_string(epoch + 1) +
                                ": lower the learning rate");
    }
    if (progress && !progress(p)) return Cancelled("training was cancelled");
  }
  impl->net->eval();
  return std::unique_ptr<ClassifierModel>(std::move(impl));
}

StatusOr<std::vector<float>> TorchModel::PredictBatch(std::span<const float> rows,
                                                      std::size_t count) const {
  std::vector<float> out(count * classes_);
  if (count == 0) return out;
  std::lock_guard lock(TorchMutex());
  UseThreads(options_.threads);
  torch::NoGradGuard no_grad;
  const torch::Tensor x = (Inputs(rows, count) - mean) * scale;
  const torch::Tensor p = torch::softmax(net->forward(x), 1).contiguous();
  std::memcpy(out.data(), p.data_ptr<float>(), out.size() * sizeof(float));
  return out;
}

// Layout: kMagic; u64 input, max_pool, classes, hidden count, each width; float dropout; the
// standardisation's mean and scale (network input floats each); then per linear layer its
// weight (out x in) and bias (out), float32.
std::string TorchModel::Serialize() const {
  std::string out(kMagic);
  const TorchModel& m = *this;
  for (std::uint64_t v :
       {static_cast<std::uint64_t>(m.input_), static_cast<std::uint64_t>(m.options_.max_pool),
        static_cast<std::uint64_t>(m.classes_),
        static_cast<std::uint64_t>(m.options_.hidden.size())}) {
    Write(out, v);
  }
  for (std::size_t h : m.options_.hidden) Write(out, static_cast<std::uint64_t>(h));
  Write(out, m.options_.dropout);
  std::vector<torch::Tensor> tensors = {m.mean, m.scale};
  for (const torch::Tensor& t : Weights(m.net)) tensors.push_back(t);
  for (const torch::Tensor& t : tensors) {
    const torch::Tensor c = t.detach().contiguous();
    out.append(reinterpret_cast<const char*>(c.data_ptr<float>()),
               static_cast<std::size_t>(c.numel()) * sizeof(float));
  }
  return out;
}

StatusOr<std::unique_ptr<ClassifierModel>> Deserialize(std::string_view bytes, unsigned threads) {
  const Status bad = InvalidArgument("not an orthonet classifier (truncated or foreign data)");
  Reader in(bytes);
  if (!in.Skip(kMagic)) return bad;
  std::uint64_t input = 0, max_pool = 0, classes = 0, layers = 0;
  if (!in.Read(input) || !in.Read(max_pool) || !in.Read(classes) || !in.Read(layers)) return bad;
  if (layers > 8 || classes < 2 || classes > 1'000'000 || input == 0 || input > 1'000'000 ||
      (max_pool != 0 && input % max_pool != 0)) {
    return bad;
  }
  auto impl = std::make_unique<TorchModel>();
  impl->options_.threads = threads == 0 ? 1 : threads;
  impl->options_.max_pool = max_pool;
  impl->options_.hidden.clear();
  for (std::uint64_t i = 0; i < layers; ++i) {
    std::uint64_t h = 0;
    if (!in.Read(h) || h == 0 || h > 16384) return bad;
    impl->options_.hidden.push_back(h);
  }
  if (!in.Read(impl->options_.dropout)) return bad;
  impl->input_ = input;
  impl->network = max_pool ? max_pool : input;
  impl->classes_ = classes;

  std::lock_guard lock(TorchMutex());
  torch::NoGradGuard no_grad;
  impl->net = MakeNetwork(impl->network, classes, impl->options_);
  const auto width = static_cast<std::int64_t>(impl->network);
  impl->mean = torch::empty({width});
  impl->scale = torch::empty({width});
  std::vector<torch::Tensor> tensors = {impl->mean, impl->scale};
  for (const torch::Tensor& t : Weights(impl->net)) tensors.push_back(t);
  for (torch::Tensor& t : tensors) {
    if (!in.ReadFloats(t.data_ptr<float>(), static_cast<std::size_t>(t.numel()))) return bad;
  }
  if (!in.done()) return bad;
  impl->net->eval();
  return std::unique_ptr<ClassifierModel>(std::move(impl));
}

}  // namespace
}  // namespace orthonet

// The module's one entry point (classifier_backend.h).
extern "C" __attribute__((visibility("default"))) const orthonet::ClassifierBackend*
orthonet_classifier_backend_v1() {
  static const orthonet::ClassifierBackend backend{orthonet::Train, orthonet::Deserialize};
  return &backend;
}
