// The convolutions of an ONNX network as read by OpenCV DNN, in file order with the ReLU6 and
// residual add after each: what the libtorch engine rebuilds (torch_cnn_backend.h). Layers of
// other kinds are not described; CnnEncoder checks the rebuilt network against OpenCV's output.
#pragma once

#include <opencv2/dnn.hpp>
#include <vector>

#include "encoders/torch_cnn_backend.h"

namespace orthonet {

// Spans into `net`'s weights: valid while `net` lives. Empty when it has no convolution.
std::vector<ChainConvolution> ReadConvolutionChain(cv::dnn::Net& net);

}  // namespace orthonet
