// MobileNet-v2 run by libtorch, built from the ONNX file's own weights (read through OpenCV DNN,
// which parses the file for the daemon): the candidate engine of issue 44 that the engine
// comparison measures beside OpenCV DNN. Float32 reproduces OpenCV's features to about 1e-6;
// bfloat16 uses the CPU's BF16 instructions through libtorch's oneDNN.
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

namespace orthonet {

class TorchMobileNet {
 public:
  // The network's convolutions in file order, each with its ReLU6 and residual add; `type` is
  // torch::kFloat or torch::kBFloat16, run in channels-last memory format.
  TorchMobileNet(const std::string& onnx_path, torch::ScalarType type);
  // NCHW float input (the encoder's normalised blob) -> N x 1280 float (the pooled feature).
  torch::Tensor Features(const torch::Tensor& input) const;

 private:
  struct Conv {
    torch::Tensor weight, bias;
    int stride = 1, pad = 0, groups = 1;
    bool relu6 = false;     // followed by ReLU6
    bool residual = false;  // a block's projection whose output adds the block's input
  };
  std::vector<Conv> convs_;
  torch::ScalarType type_;
};

}  // namespace orthonet
