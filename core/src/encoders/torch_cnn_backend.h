// The seam between CnnEncoder and libtorch: a network rebuilt from the ONNX file's convolutions,
// and the entry point of the module that builds it. The module (torch_cnn.cpp) is loaded only by
// a daemon whose cnn_engine asks for libtorch, so that OpenCV-only processes pay nothing for it.
#pragma once

#include <cstdint>
#include <memory>
#include <span>

#include "orthonet/core/status.h"

namespace orthonet {

// One convolution of a chain like MobileNet-v2's, in file order, with what follows it. The
// spans point into the OpenCV network that was read; they are valid only during `build`.
struct ChainConvolution {
  std::span<const float> weight;  // out x in/groups x kh x kw
  std::span<const float> bias;    // out
  std::int64_t out = 0, in = 0, kh = 0, kw = 0;
  int stride = 1, pad = 0, groups = 1;
  bool relu6 = false;     // followed by ReLU6
  bool residual = false;  // a block's projection whose output adds the block's input
};

class TorchCnn {
 public:
  virtual ~TorchCnn() = default;
  // `images` normalised NCHW float images of side x side (CnnEncoder::Blob) -> images x channels
  // floats: the last convolution's output averaged over its positions, in `features`.
  virtual Status Features(std::span<const float> blob, std::int64_t images, std::int64_t side,
                          std::span<float> features) const = 0;
  virtual std::int64_t channels() const = 0;
};

enum class TorchPrecision { kFloat32, kBFloat16 };

// What the module exports, as `orthonet_torch_cnn_v1` (kTorchCnnSymbol).
struct TorchCnnBackend {
  StatusOr<std::unique_ptr<TorchCnn>> (*build)(std::span<const ChainConvolution> chain,
                                               TorchPrecision precision, unsigned threads);
};
inline constexpr const char* kTorchCnnSymbol = "orthonet_torch_cnn_v1";

}  // namespace orthonet
