// The libtorch engine of CnnEncoder, built as a module (torch_cnn_backend.h): the ONNX file's
// convolution chain run by libtorch's oneDNN kernels in channels-last memory format, in float32
// or in bfloat16 on the CPU's BF16 instructions (docs/results/speed.md).
#include <torch/torch.h>

#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <future>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "encoders/torch_cnn_backend.h"

namespace orthonet {
namespace {

// Every libtorch call of this module runs on one thread of the process. Each thread that runs
// libtorch's parallel loops keeps an OpenMP team of its own, and with a second team in the
// process (the loading thread's, from converting the weights, or a second network's) a forward
// took 12-16 ms instead of 6.1 on this 2-core machine, from whichever thread it was called
// (docs/results/speed.md). The thread ends with the process's static objects: LeakSanitizer's
// exit-time scan crashed on it while it was still waiting.
class LibtorchThread {
 public:
  static LibtorchThread& Get() {
    static LibtorchThread thread;
    return thread;
  }

  ~LibtorchThread() {
    {
      std::lock_guard lock(mu_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }

  // Runs `work` there and waits for its status.
  Status Run(const std::function<Status()>& work) {
    std::packaged_task<Status()> task(work);
    std::future<Status> done = task.get_future();
    {
      std::lock_guard lock(mu_);
      tasks_.push_back(std::move(task));
    }
    wake_.notify_one();
    return done.get();
  }

 private:
  LibtorchThread() = default;

  void Serve() {
    for (;;) {
      std::packaged_task<Status()> task;
      {
        std::unique_lock lock(mu_);
        wake_.wait(lock, [&] { return stop_ || !tasks_.empty(); });
        if (tasks_.empty()) return;
        task = std::move(tasks_.front());
        tasks_.pop_front();
      }
      task();
    }
  }

  std::mutex mu_;
  std::condition_variable wake_;
  std::deque<std::packaged_task<Status()>> tasks_;
  bool stop_ = false;
  std::thread thread_{[this] { Serve(); }};  // last: it starts once the members above exist
};

Status OnLibtorchThread(const std::function<Status()>& work) {
  return LibtorchThread::Get().Run(work);
}

// On the libtorch thread: its OpenMP thread count, set where a network asks for another.
void UseThreads(int threads) {
  static int current = 0;
  if (threads > 0 && threads != current) {
    torch::set_num_threads(threads);
    current = threads;
  }
}

class ConvolutionChain final : public TorchCnn {
 public:
  ConvolutionChain(TorchPrecision precision, unsigned threads)
      : type_(precision == TorchPrecision::kBFloat16 ? torch::kBFloat16 : torch::kFloat),
        threads_(static_cast<int>(threads)) {}

  // Copies the weights (the spans point into the caller's network), on the libtorch thread like
  // every libtorch call: converting them runs parallel loops too.
  Status Load(std::span<const ChainConvolution> chain) {
    return OnLibtorchThread([&] {
      UseThreads(threads_);
      try {
        for (const ChainConvolution& c : chain) {
          Layer layer;
          layer.weight =
              torch::from_blob(const_cast<float*>(c.weight.data()), {c.out, c.in, c.kh, c.kw})
                  .to(type_, /*non_blocking=*/false, /*copy=*/true)
                  .contiguous(torch::MemoryFormat::ChannelsLast);
          layer.bias = torch::from_blob(const_cast<float*>(c.bias.data()), {c.out})
                           .to(type_, /*non_blocking=*/false, /*copy=*/true);
          layer.stride = c.stride;
          layer.pad = c.pad;
          layer.groups = c.groups;
          layer.relu6 = c.relu6;
          layer.residual = c.residual;
          layers_.push_back(std::move(layer));
        }
        return Status::Ok();
      } catch (const std::exception& e) {
        return Internal(std::string("libtorch could not build the network: ") + e.what());
      }
    });
  }

  std::int64_t channels() const override { return layers_.back().weight.size(0); }

  Status Features(std::span<const float> blob, std::int64_t images, std::int64_t side,
                  std::span<float> features) const override {
    return OnLibtorchThread([&] {
      UseThreads(threads_);
      return FeaturesHere(blob, images, side, features);
    });
  }

 private:
  Status FeaturesHere(std::span<const float> blob, std::int64_t images, std::int64_t side,
                      std::span<float> features) const {
    try {
      c10::InferenceMode inference;
      torch::Tensor x = torch::from_blob(const_cast<float*>(blob.data()), {images, 3, side, side})
                            .to(type_)
                            .contiguous(torch::MemoryFormat::ChannelsLast);
      torch::Tensor block_input;
      for (std::size_t i = 0; i < layers_.size(); ++i) {
        const Layer& c = layers_[i];
        x = torch::conv2d(x, c.weight, c.bias, c.stride, c.pad, 1, c.groups);
        if (c.relu6) {
          x = torch::clamp(x, 0, 6);
        } else {
          // A block ends with its linear projection; the next block starts from here.
          if (c.residual) x = x + block_input;
          block_input = x;
        }
        if (i == 0) block_input = x;
      }
      const torch::Tensor pooled = x.mean({2, 3}).to(torch::kFloat).contiguous();
      if (static_cast<std::size_t>(pooled.numel()) != features.size()) {
        return Internal("the libtorch network gave " + std::to_string(pooled.numel()) +
                        " values where " + std::to_string(features.size()) + " were expected");
      }
      std::copy_n(pooled.data_ptr<float>(), features.size(), features.data());
      return Status::Ok();
    } catch (const std::exception& e) {
      return Internal(std::string("libtorch forward failed: ") + e.what());
    }
  }

  struct Layer {
    torch::Tensor weight, bias;
    int stride = 1, pad = 0, groups = 1;
    bool relu6 = false, residual = false;
  };
  std::vector<Layer> layers_;
  torch::ScalarType type_;
  int threads_;
};

StatusOr<std::unique_ptr<TorchCnn>> Build(std::span<const ChainConvolution> chain,
                                          TorchPrecision precision, unsigned threads) {
  if (chain.empty()) return InvalidArgument("the network has no convolutions");
  auto network = std::make_unique<ConvolutionChain>(precision, threads);
  if (Status s = network->Load(chain); !s.ok()) return s;
  return std::unique_ptr<TorchCnn>(std::move(network));
}

}  // namespace
}  // namespace orthonet

extern "C" __attribute__((visibility("default"))) const orthonet::TorchCnnBackend*
orthonet_torch_cnn_v1() {
  static const orthonet::TorchCnnBackend backend{orthonet::Build};
  return &backend;
}
