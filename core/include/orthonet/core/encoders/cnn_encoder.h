// CnnEncoder: OrthographicNet's object representation (paper sections III-IV). The three
// orthographic projections are rendered as images, run through an ImageNet-pretrained CNN as one
// batch of 3 (OpenCV DNN or libtorch, see CnnEngine), and the three view features are pooled
// element-wise into one descriptor. The default backbone is MobileNet-v2 with its 1280-d pooled
// feature.
#pragma once

#include "orthonet/core/status.h"

#include <array>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "orthonet/core/encoders/encoder.h"
#include "orthonet/core/encoders/encoder_defaults.h"
#include "orthonet/core/encoders/pooling.h"
#include "orthonet/core/encoders/view_renderer.h"

namespace orthonet {

// How a feature_output that is a spatial map [N, C, h, w] becomes C values per image, or stays
// whole (kNone: C*h*w values, channel-major). Measured on ModelNet10 (docs/results/modelnet10.md):
// none of them beats the model's own average-pooled `feature` beyond one standard error.
enum class MapPooling { kAvg, kMax, kGem, kNone };
// "avg", "max", "gem<p>" (e.g. gem3) or "none"; Parse sets gem_power from "gem<p>".
std::string MapPoolingName(MapPooling pooling, float gem_power);
StatusOr<MapPooling> ParseMapPooling(const std::string& name, float& gem_power);

// What runs the network. OpenCV DNN reads any ONNX backbone; libtorch (a module, in the
// orthonet-classifier package) rebuilds a MobileNet-style chain of convolutions and runs it on
// oneDNN's kernels, in float32 (the same features to about 1e-6, so the same fingerprint) or in
// bfloat16 (its own fingerprint). auto: libtorch float32 where its module loads and reproduces
// OpenCV's features, else OpenCV. OpenCV is the default: libtorch's forward is 2.2x as fast on
// an idle machine but its tail latency suffers when other processes want the cores
// (docs/results/speed.md).
enum class CnnEngine { kAuto, kOpenCv, kTorch, kTorchBf16 };
// "auto", "opencv", "torch" or "torch-bf16".
const char* CnnEngineName(CnnEngine engine);
StatusOr<CnnEngine> ParseCnnEngine(const std::string& name);

struct CnnOptions {
  std::string model_path;                  // ONNX file
  std::string feature_output = "feature";  // name of the feature output (or of a spatial map)
  std::size_t feature_dim = 1280;
  MapPooling map_pooling = MapPooling::kAvg;  // only for a map output
  float gem_power = 3.0f;                     // generalised mean: (mean x^p)^(1/p)
  bool rgb = true;                            // network expects RGB channel order (torchvision)
  float scale = 1.0f / 255.0f;                // pixel scale before mean/std
  std::array<float, 3> mean = {0.485f, 0.456f, 0.406f};  // per channel, in network order
  std::array<float, 3> std = {0.229f, 0.224f, 0.225f};
  int threads = 0;  // cv::setNumThreads and libtorch's; 0 = the libraries' defaults
  CnnEngine engine = CnnEngine::kOpenCv;
  // render.resolution is the network input size. Defaults: point-density images and
  // concatenated view features, the best configuration measured on ModelNet10
  // (docs/results/modelnet10.md).
  RenderOptions render = {.kind = ImageKind::kDensity};
  Pooling pooling = Pooling::kConcat;
  // Unknown threshold; < 0 = the calibrated default for the pooling (CnnUnknownDistance), 0 = never
  // unknown.
  float unknown_distance = -1;

  // OK when every field is in its range; else INVALID_ARGUMENT naming the setting (as orthonetd
  // calls it) and what it accepts.
  Status Validate() const;
};

class CnnEncoder final : public Encoder {
 public:
  ~CnnEncoder() override;
  // Loads the network and checks that `feature_output` has `feature_dim` values.
  static StatusOr<std::unique_ptr<CnnEncoder>> Load(const CnnOptions& options);

  std::string name() const override { return "cnn"; }
  std::string fingerprint() const override { return fingerprint_; }
  std::size_t dimension() const override;
  std::string network_engine() const override { return CnnEngineName(engine_); }
  float default_unknown_distance() const override;
  NeighbourRule default_neighbour_rule() const override { return kCnnDefaults.rule; }
  StoredFrames default_stored_frames() const override { return kCnnDefaults.stored_frames; }
  StatusOr<Descriptor> Encode(const PreparedObject& object) const override;
  StatusOr<std::vector<Descriptor>> EncodeBatch(
      std::span<const PreparedObject* const> objects) const override;
  // Stage renders the three views (the caller's thread); EncodeStaged runs the network on them.
  StatusOr<std::unique_ptr<StagedObject>> Stage(const PreparedObject& object) const override;
  StatusOr<std::vector<Descriptor>> EncodeStaged(
      std::span<const StagedObject* const> objects) const override;
  // Plans the networks for chunks of up to `objects` objects (see the .cpp) and runs each once.
  Status WarmUp(std::size_t objects, std::stop_token stop) const override;

  // The network on a batch of 8-bit images (1 or 3 channels, any size; resized to the input
  // size). Returns one row per image of the named output (e.g. "feature" or "output" logits).
  StatusOr<cv::Mat> Forward(const std::vector<cv::Mat>& images, const std::string& output) const;
  // The three view images of an object, as the network sees them (before normalisation).
  std::array<cv::Mat, 3> Render(const PreparedObject& object) const;
  const CnnOptions& options() const { return options_; }
  // The engine that runs the feature output (never kAuto), and, where auto or a libtorch engine
  // fell back to OpenCV, why (else empty).
  CnnEngine engine() const { return engine_; }
  const std::string& engine_fallback() const { return engine_fallback_; }
  // A libtorch engine's features against OpenCV DNN's on probe images when it was chosen: the
  // L2 norm of the difference over OpenCV's (0 for opencv).
  double engine_difference() const { return engine_difference_; }
  // Images per batch of each network planned so far (one network per batch size), ascending.
  std::vector<std::size_t> NetworkBatchSizes() const;
  // sha256 of the model file, hex.
  const std::string& model_sha256() const { return model_sha256_; }
  // The network's input for these view images: N x 3 x side x side floats, scaled and normalised
  // per channel as the model expects (what Forward feeds OpenCV DNN; another engine takes the
  // same).
  cv::Mat Blob(const std::vector<cv::Mat>& images) const;

 private:
  // The OpenCV DNN networks, one per batch size, and the model bytes they are read from
  // (cnn_encoder.cpp): OpenCV DNN stays out of this header.
  struct Networks;
  CnnEncoder(CnnOptions options, std::unique_ptr<Networks> networks, std::string sha);
  // One row of C values per image of a [N, C, h, w] output, by options_.map_pooling.
  cv::Mat PoolMap(const cv::Mat& map) const;
  // Builds the libtorch network of `engine` from the OpenCV one and checks that it reproduces
  // the feature output; the error says why not.
  Status UseTorch(CnnEngine engine);
  // The fingerprint, from the options and the engine.
  void SetFingerprint();

  CnnOptions options_;
  std::string model_sha256_;
  std::string fingerprint_;
  CnnEngine engine_ = CnnEngine::kOpenCv;
  std::string engine_fallback_;
  double engine_difference_ = 0;
  std::unique_ptr<Networks> networks_;
};

}  // namespace orthonet
