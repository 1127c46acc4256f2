#include "encoders/convolution_chain.h"

#include <opencv2/dnn/all_layers.hpp>
#include <string>

namespace orthonet {

std::vector<ChainConvolution> ReadConvolutionChain(cv::dnn::Net& net) {
  std::vector<ChainConvolution> chain;
  for (const std::string& name : net.getLayerNames()) {
    const cv::Ptr<cv::dnn::Layer> layer = net.getLayer(name);
    if (const auto conv = layer.dynamicCast<cv::dnn::BaseConvolutionLayer>()) {
      if (layer->blobs.size() < 2 || layer->blobs[0].dims != 4 || conv->strides.empty() ||
          conv->pads_begin.empty()) {
        return {};  // not a convolution this chain can describe
      }
      const cv::Mat& w = layer->blobs[0];
      const cv::Mat& b = layer->blobs[1];
      ChainConvolution c;
      c.weight = {w.ptr<float>(), w.total()};
      c.bias = {b.ptr<float>(), b.total()};
      c.out = w.size[0];
      c.in = w.size[1];
      c.kh = w.size[2];
      c.kw = w.size[3];
      c.stride = static_cast<int>(conv->strides[0]);
      c.pad = static_cast<int>(conv->pads_begin[0]);
      chain.push_back(c);
    } else if (layer->type == "ReLU6" && !chain.empty()) {
      chain.back().relu6 = true;
    } else if (layer->type == "Eltwise" && !chain.empty()) {
      chain.back().residual = true;
    }
  }
  // A depthwise convolution has one input channel per filter where its input has many.
  std::int64_t channels = 3;
  for (ChainConvolution& c : chain) {
    if (c.in == 1 && channels > 1) c.groups = static_cast<int>(channels);
    channels = c.out;
  }
  return chain;
}

}  // namespace orthonet
