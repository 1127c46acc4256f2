#include "torch_mobilenet.h"

#include <opencv2/dnn.hpp>
#include <opencv2/dnn/all_layers.hpp>
#include <stdexcept>

namespace orthonet {

TorchMobileNet::TorchMobileNet(const std::string& onnx_path, torch::ScalarType type) : type_(type) {
  cv::dnn::Net net = cv::dnn::readNet(onnx_path);
  for (const std::string& name : net.getLayerNames()) {
    const cv::Ptr<cv::dnn::Layer> layer = net.getLayer(name);
    if (const auto conv = layer.dynamicCast<cv::dnn::BaseConvolutionLayer>()) {
      const cv::Mat& w = layer->blobs.at(0);
      const cv::Mat& b = layer->blobs.at(1);
      Conv c;
      c.weight = torch::from_blob(const_cast<float*>(w.ptr<float>()),
                                  {w.size[0], w.size[1], w.size[2], w.size[3]})
                     .to(type, /*non_blocking=*/false, /*copy=*/true)
                     .contiguous(torch::MemoryFormat::ChannelsLast);
      // Copies: the blobs go with `net` at the end of this constructor.
      c.bias = torch::from_blob(const_cast<float*>(b.ptr<float>()), {w.size[0]})
                   .to(type, /*non_blocking=*/false, /*copy=*/true);
      const std::vector<std::size_t> strides = conv->strides, pads = conv->pads_begin;
      c.stride = static_cast<int>(strides.at(0));
      c.pad = static_cast<int>(pads.at(0));
      convs_.push_back(std::move(c));
    } else if (layer->type == "ReLU6" && !convs_.empty()) {
      convs_.back().relu6 = true;
    } else if (layer->type == "Eltwise" && !convs_.empty()) {
      convs_.back().residual = true;
    }
  }
  if (convs_.empty()) throw std::runtime_error(onnx_path + " has no convolutions");
  // A depthwise convolution has one input channel per filter where its input has many.
  std::int64_t channels = 3;
  for (Conv& c : convs_) {
    if (c.weight.size(1) == 1 && channels > 1) c.groups = static_cast<int>(channels);
    channels = c.weight.size(0);
  }
}

torch::Tensor TorchMobileNet::Features(const torch::Tensor& input) const {
  torch::Tensor x = input.to(type_).contiguous(torch::MemoryFormat::ChannelsLast);
  torch::Tensor block_input;
  for (std::size_t i = 0; i < convs_.size(); ++i) {
    const Conv& c = convs_[i];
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
  return x.mean({2, 3}).to(torch::kFloat).contiguous();
}

}  // namespace orthonet
