#include "orthonet/core/encoders/cnn_encoder.h"

#include <openssl/evp.h>

#include <map>
#include <mutex>
#include <opencv2/dnn.hpp>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "encoders/convolution_chain.h"
#include "encoders/torch_cnn_module.h"
#include "file_bytes.h"
#include "orthonet/core/encoders/projection.h"
#include "orthonet/core/status_macros.h"

namespace orthonet {

namespace {

std::string Sha256Hex(const std::string& bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_Digest(bytes.data(), bytes.size(), digest, &len, EVP_sha256(), nullptr);
  std::ostringstream os;
  for (unsigned int i = 0; i < len; ++i) {
    os << std::hex << std::setw(2) << std::setfill('0') << static_cast<int>(digest[i]);
  }
  return os.str();
}

StatusOr<cv::dnn::Net> ReadNet(const std::string& model, const std::string& path) {
  cv::dnn::Net net;
  try {
    net = cv::dnn::readNetFromONNX(model.data(), model.size());
  } catch (const cv::Exception& e) {
    return InvalidArgument("cannot load ONNX model " + path + ": " + e.what());
  }
  if (net.empty()) return InvalidArgument("ONNX model " + path + " has no layers");
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  return net;
}

// OpenCV DNN re-plans and re-allocates every layer when the input shape changes (measured with
// MobileNet-v2: batch 24 alternating with other sizes 230-320 ms instead of 137 ms), so each
// batch size gets a network of its own, up to this many; further sizes share the 3-image one.
constexpr std::size_t kMaxNetsBySize = 16;
constexpr std::size_t kImagesPerObject = 3;

// Objects go through the network in chunks of 1, 2, 4 or 8 (a batch of 7 runs as 4 + 2 + 1), so
// that a few networks serve every batch, each already planned (WarmUp) before the first request.
// Larger chunks would cost memory and gain nothing here: per image, a forward of 3 images and
// one of 24 take within 1% of each other (orthonet_stage_benchmark, BM_CnnForwardBatch).
constexpr std::size_t kLargestChunkObjects = 8;

std::size_t ChunkObjects(std::size_t remaining) {
  std::size_t chunk = 1;
  while (chunk * 2 <= std::min(remaining, kLargestChunkObjects)) chunk *= 2;
  return chunk;
}

// What Stage leaves for the shared forward: the object's three view images, and which encoder
// rendered them (another one may render differently).
struct RenderedViews final : StagedObject {
  const CnnEncoder* by = nullptr;
  std::array<cv::Mat, 3> images;
};

// How far the libtorch network's features may be from OpenCV's on the probe images (the L2 norm
// of the difference over that of OpenCV's): float32 differs in the order of summation only,
// bfloat16 keeps 8 bits of mantissa. A misread network (a lost residual, a wrong group count)
// differs by the order of 1. MobileNet-v2's measured differences: docs/results/speed.md.
constexpr double kFloat32Tolerance = 1e-4;
constexpr double kBFloat16Tolerance = 0.25;

// Views that exercise every channel of the network: a blank one and two of seeded noise.
std::vector<cv::Mat> ProbeImages(int side) {
  std::vector<cv::Mat> images = {cv::Mat(side, side, CV_8U, cv::Scalar(255))};
  cv::RNG random(44);
  for (int k = 0; k < 2; ++k) {
    cv::Mat noise(side, side, CV_8U);
    random.fill(noise, cv::RNG::UNIFORM, 0, 256);
    images.push_back(noise);
  }
  return images;
}

// libtorch's features of a blob of `images` views of side x side: images x channels floats.
StatusOr<cv::Mat> TorchFeatures(const TorchCnn& torch, const cv::Mat& blob, int images, int side) {
  cv::Mat features(images, static_cast<int>(torch.channels()), CV_32F);
  ORTHONET_RETURN_IF_ERROR(torch.Features({blob.ptr<float>(), blob.total()}, images, side,
                                          {features.ptr<float>(), features.total()}));
  return features;
}

}  // namespace

const char* CnnEngineName(CnnEngine engine) {
  switch (engine) {
    case CnnEngine::kAuto:
      return "auto";
    case CnnEngine::kOpenCv:
      return "opencv";
    case CnnEngine::kTorch:
      return "torch";
    case CnnEngine::kTorchBf16:
      return "torch-bf16";
  }
  return "?";
}

StatusOr<CnnEngine> ParseCnnEngine(const std::string& name) {
  for (CnnEngine e :
       {CnnEngine::kAuto, CnnEngine::kOpenCv, CnnEngine::kTorch, CnnEngine::kTorchBf16}) {
    if (name == CnnEngineName(e)) return e;
  }
  return InvalidArgument("cnn_engine must be auto, opencv, torch or torch-bf16, got '" + name +
                         "'");
}

std::string MapPoolingName(MapPooling pooling, float gem_power) {
  switch (pooling) {
    case MapPooling::kAvg:
      return "avg";
    case MapPooling::kMax:
      return "max";
    case MapPooling::kGem: {
      std::ostringstream os;
      os << "gem" << gem_power;
      return os.str();
    }
    case MapPooling::kNone:
      return "none";
  }
  return "?";
}

StatusOr<MapPooling> ParseMapPooling(const std::string& name, float& gem_power) {
  if (name == "avg") return MapPooling::kAvg;
  if (name == "max") return MapPooling::kMax;
  if (name == "none") return MapPooling::kNone;
  if (name.rfind("gem", 0) == 0) {
    if (name.size() > 3) {
      std::size_t used = 0;
      float p = 0;
      try {
        p = std::stof(name.substr(3), &used);
      } catch (const std::exception&) {
      }
      if (used != name.size() - 3 || !(p > 0)) {
        return InvalidArgument("map pooling '" + name + "': gem<p> needs a power > 0, e.g. gem3");
      }
      gem_power = p;
    }
    return MapPooling::kGem;
  }
  return InvalidArgument("map pooling '" + name + "': avg, max, gem<p> (e.g. gem3) or none");
}

struct CnnEncoder::Networks {
  std::string model;  // the ONNX bytes that were hashed, for further networks
  std::mutex mu;      // cv::dnn::Net::forward is not reentrant
  std::map<std::size_t, cv::dnn::Net> by_size;  // images per batch -> network
  std::unique_ptr<TorchCnn> torch;              // the feature output's, with a libtorch engine

  // The network kept for batches of `images` images (the caller holds mu).
  cv::dnn::Net& For(std::size_t images, const std::string& path) {
    if (auto it = by_size.find(images); it != by_size.end()) return it->second;
    if (by_size.size() < kMaxNetsBySize) {
      // The model was readable and valid at Load; a failure now leaves the shared network in use.
      StatusOr<cv::dnn::Net> net = ReadNet(model, path);
      if (net.ok()) return by_size.emplace(images, std::move(net).value()).first->second;
    }
    return by_size.at(kImagesPerObject);
  }
};

CnnEncoder::~CnnEncoder() = default;

StatusOr<std::unique_ptr<CnnEncoder>> CnnEncoder::Load(const CnnOptions& options) {
  if (options.model_path.empty()) return InvalidArgument("cnn encoder needs a model path");
  if (Status s = options.Validate(); !s.ok()) return s;
  // The bytes that are hashed are the bytes that are loaded.
  std::optional<std::string> model = ReadFileBytes(options.model_path);
  if (!model) return NotFound("cannot read CNN model " + options.model_path);
  const std::string sha = Sha256Hex(*model);
  ORTHONET_RETURN_IF_ERROR(CheckMargin(options.render.margin));
  ORTHONET_RETURN_IF_ERROR(CheckNormalNeighbours(options.render.normal_neighbours));
  StatusOr<cv::dnn::Net> net = ReadNet(*model, options.model_path);
  if (!net.ok()) return net.status();
  if (options.threads > 0) cv::setNumThreads(options.threads);
  auto networks = std::make_unique<Networks>();
  networks->model = std::move(*model);
  networks->by_size.emplace(kImagesPerObject, std::move(net).value());
  std::unique_ptr<CnnEncoder> encoder(new CnnEncoder(options, std::move(networks), sha));
  // One forward on blank views proves the output exists with the promised size; it runs at one
  // object's batch (3 images), so that network is ready before the first request.
  const cv::Mat blank(options.render.resolution, options.render.resolution, CV_8U, cv::Scalar(255));
  StatusOr<cv::Mat> probe = encoder->Forward({blank, blank, blank}, options.feature_output);
  if (!probe.ok()) return probe.status();
  if (static_cast<std::size_t>(probe->cols) != options.feature_dim) {
    return InvalidArgument("model output '" + options.feature_output + "' has " +
                           std::to_string(probe->cols) + " values, configured feature_dim is " +
                           std::to_string(options.feature_dim));
  }
  if (options.engine != CnnEngine::kOpenCv) {
    const CnnEngine wanted =
        options.engine == CnnEngine::kAuto ? CnnEngine::kTorch : options.engine;
    if (Status torch = encoder->UseTorch(wanted); !torch.ok()) {
      if (options.engine != CnnEngine::kAuto) {
        return Status(torch.code(), "cnn_engine " + std::string(CnnEngineName(options.engine)) +
                                        ": " + torch.message() +
                                        " (cnn_engine opencv runs any model)");
      }
      encoder->engine_fallback_ = torch.message();
    }
  }
  return encoder;
}

Status CnnEncoder::UseTorch(CnnEngine engine) {
  ORTHONET_ASSIGN_OR_RETURN(const TorchCnnBackend* backend, LoadTorchCnnBackend());
  const unsigned threads = options_.threads > 0 ? static_cast<unsigned>(options_.threads)
                                                : std::max(1u, std::thread::hardware_concurrency());
  const TorchPrecision precision =
      engine == CnnEngine::kTorchBf16 ? TorchPrecision::kBFloat16 : TorchPrecision::kFloat32;
  std::unique_ptr<TorchCnn> torch;
  {
    std::lock_guard lock(networks_->mu);
    const std::vector<ChainConvolution> chain =
        ReadConvolutionChain(networks_->by_size.at(kImagesPerObject));
    if (chain.empty()) return FailedPrecondition("the model is not a chain of convolutions");
    ORTHONET_ASSIGN_OR_RETURN(torch, backend->build(chain, precision, threads));
  }
  if (static_cast<std::size_t>(torch->channels()) != options_.feature_dim) {
    return FailedPrecondition("the model's last convolution has " +
                              std::to_string(torch->channels()) + " channels, not the " +
                              std::to_string(options_.feature_dim) + " of cnn_feature_dim");
  }
  const std::vector<cv::Mat> probe = ProbeImages(options_.render.resolution);
  ORTHONET_ASSIGN_OR_RETURN(const cv::Mat reference, Forward(probe, options_.feature_output));
  ORTHONET_ASSIGN_OR_RETURN(const cv::Mat features,
                            TorchFeatures(*torch, Blob(probe), static_cast<int>(probe.size()),
                                          options_.render.resolution));
  const double error = cv::norm(features, reference, cv::NORM_L2) /
                       std::max(cv::norm(reference, cv::NORM_L2), 1e-12);
  const double tolerance =
      precision == TorchPrecision::kBFloat16 ? kBFloat16Tolerance : kFloat32Tolerance;
  if (!(error <= tolerance)) {
    std::ostringstream os;
    os << "libtorch's network (the model's convolutions, the last one averaged over its "
          "positions) does not reproduce output '"
       << options_.feature_output << "' (relative difference " << error
       << " against OpenCV DNN, at most " << tolerance << " allowed)";
    return FailedPrecondition(os.str());
  }
  {
    std::lock_guard lock(networks_->mu);
    networks_->torch = std::move(torch);
  }
  engine_ = engine;
  engine_difference_ = error;
  SetFingerprint();
  return Status::Ok();
}

CnnEncoder::CnnEncoder(CnnOptions options, std::unique_ptr<Networks> networks, std::string sha)
    : options_(std::move(options)), model_sha256_(std::move(sha)), networks_(std::move(networks)) {
  SetFingerprint();
}

void CnnEncoder::SetFingerprint() {
  std::ostringstream os;
  os << "cnn/v1/model=sha256:" << model_sha256_.substr(0, 16) << "/out=" << options_.feature_output
     << "/" << (options_.rgb ? "rgb" : "bgr") << "/scale=" << options_.scale
     << "/mean=" << options_.mean[0] << "," << options_.mean[1] << "," << options_.mean[2]
     << "/std=" << options_.std[0] << "," << options_.std[1] << "," << options_.std[2]
     << "/render=" << DescribeRender(options_.render) << "/pool=" << PoolingName(options_.pooling);
  // Only a map output is pooled spatially; the default (avg) keeps older fingerprints valid.
  if (options_.map_pooling != MapPooling::kAvg) {
    os << "/map=" << MapPoolingName(options_.map_pooling, options_.gem_power);
  }
  // libtorch float32 computes OpenCV's features (UseTorch checks it), so only bfloat16's differ.
  if (engine_ == CnnEngine::kTorchBf16) os << "/engine=" << CnnEngineName(engine_);
  fingerprint_ = os.str();
}

float CnnEncoder::default_unknown_distance() const {
  if (options_.unknown_distance >= 0) return options_.unknown_distance;
  return CnnUnknownDistance(options_.pooling);
}

std::size_t CnnEncoder::dimension() const {
  return PooledDimension(options_.pooling, options_.feature_dim);
}

cv::Mat CnnEncoder::Blob(const std::vector<cv::Mat>& images) const {
  std::vector<cv::Mat> bgr;
  bgr.reserve(images.size());
  for (const cv::Mat& img : images) {
    cv::Mat c3;
    if (img.channels() == 1) {
      cv::cvtColor(img, c3, cv::COLOR_GRAY2BGR);  // the network needs 3 channels
    } else {
      c3 = img;
    }
    bgr.push_back(c3);
  }
  const int side = options_.render.resolution;
  cv::Mat blob = cv::dnn::blobFromImages(bgr, options_.scale, cv::Size(side, side), cv::Scalar(),
                                         /*swapRB=*/options_.rgb, /*crop=*/false);
  // blobFromImages cannot divide by a per-channel std: normalise each channel plane here.
  const int n = blob.size[0], plane = blob.size[2] * blob.size[3];
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) {
      float* p = blob.ptr<float>(i, c);
      const float m = options_.mean[c], inv = 1.0f / options_.std[c];
      for (int k = 0; k < plane; ++k) p[k] = (p[k] - m) * inv;
    }
  }
  return blob;
}

StatusOr<cv::Mat> CnnEncoder::Forward(const std::vector<cv::Mat>& images,
                                      const std::string& output) const {
  if (images.empty()) return InvalidArgument("no images to run through the CNN");
  cv::Mat out;
  try {
    const cv::Mat blob = Blob(images);
    std::lock_guard lock(networks_->mu);
    if (networks_->torch && output == options_.feature_output) {
      return TorchFeatures(*networks_->torch, blob, static_cast<int>(images.size()),
                           options_.render.resolution);
    }
    cv::dnn::Net& net = networks_->For(images.size(), options_.model_path);
    net.setInput(blob);
    out = net.forward(output).clone();
  } catch (const cv::Exception& e) {
    return Internal("CNN forward failed: " + std::string(e.what()));
  }
  // A spatial map [N, C, h, w] (e.g. the last conv before the model's own average pooling).
  if (out.dims == 4 && out.size[2] * out.size[3] > 1 && options_.map_pooling != MapPooling::kNone) {
    return PoolMap(out);
  }
  return out.reshape(1, static_cast<int>(images.size()));
}

cv::Mat CnnEncoder::PoolMap(const cv::Mat& map) const {
  const int n = map.size[0], c = map.size[1], hw = map.size[2] * map.size[3];
  cv::Mat rows(n, c, CV_32F);
  const float p = options_.gem_power;
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < c; ++k) {
      const float* v = map.ptr<float>(i, k);
      float r = 0;
      switch (options_.map_pooling) {
        case MapPooling::kAvg:
          for (int j = 0; j < hw; ++j) r += v[j];
          r /= static_cast<float>(hw);
          break;
        case MapPooling::kMax:
          r = *std::max_element(v, v + hw);
          break;
        case MapPooling::kGem:
          for (int j = 0; j < hw; ++j) r += std::pow(std::max(v[j], 0.0f), p);
          r = std::pow(r / static_cast<float>(hw), 1.0f / p);
          break;
        case MapPooling::kNone:  // Forward keeps such a map whole
          break;
      }
      rows.at<float>(i, k) = r;
    }
  }
  return rows;
}

std::vector<std::size_t> CnnEncoder::NetworkBatchSizes() const {
  std::lock_guard lock(networks_->mu);
  std::vector<std::size_t> sizes;
  for (const auto& [images, net] : networks_->by_size) sizes.push_back(images);
  return sizes;
}

std::array<cv::Mat, 3> CnnEncoder::Render(const PreparedObject& object) const {
  return RenderObject(object, options_.render);
}

StatusOr<Descriptor> CnnEncoder::Encode(const PreparedObject& object) const {
  return EncodeOneByStaging(*this, object);
}

StatusOr<std::vector<Descriptor>> CnnEncoder::EncodeBatch(
    std::span<const PreparedObject* const> objects) const {
  return EncodeByStaging(*this, objects);
}

StatusOr<std::unique_ptr<StagedObject>> CnnEncoder::Stage(const PreparedObject& object) const {
  auto staged = std::make_unique<RenderedViews>();
  staged->by = this;
  staged->images = Render(object);
  return std::unique_ptr<StagedObject>(std::move(staged));
}

StatusOr<std::vector<Descriptor>> CnnEncoder::EncodeStaged(
    std::span<const StagedObject* const> objects) const {
  std::vector<Descriptor> out;
  out.reserve(objects.size());
  std::vector<cv::Mat> images;
  for (std::size_t done = 0; done < objects.size();) {
    const std::size_t chunk = ChunkObjects(objects.size() - done);
    images.clear();
    for (std::size_t i = done; i < done + chunk; ++i) {
      const auto* rendered = dynamic_cast<const RenderedViews*>(objects[i]);
      if (!rendered || rendered->by != this) return Internal("an object staged by another encoder");
      images.insert(images.end(), rendered->images.begin(), rendered->images.end());
    }
    StatusOr<cv::Mat> features = Forward(images, options_.feature_output);
    if (!features.ok()) return features.status();
    const std::size_t dim = options_.feature_dim;
    for (std::size_t i = 0; i < chunk; ++i) {
      const float* row = features->ptr<float>(static_cast<int>(kImagesPerObject * i));
      Descriptor d = Pool(options_.pooling, std::span<const float>(row, 3 * dim), dim);
      for (float v : d) {
        if (!std::isfinite(v)) return Internal("CNN produced a non-finite feature");
      }
      out.push_back(std::move(d));
    }
    done += chunk;
  }
  return out;
}

Status CnnEncoder::WarmUp(std::size_t objects, std::stop_token stop) const {
  const int side = options_.render.resolution;
  const cv::Mat blank(side, side, CV_8U, cv::Scalar(255));
  // Load already ran the one-object (3-image) network.
  for (std::size_t chunk = 2; chunk <= std::min(objects, kLargestChunkObjects); chunk *= 2) {
    if (stop.stop_requested()) {
      return Cancelled("stopped before the network for " + std::to_string(chunk) +
                       " objects was planned");
    }
    StatusOr<cv::Mat> f =
        Forward(std::vector<cv::Mat>(kImagesPerObject * chunk, blank), options_.feature_output);
    if (!f.ok()) return f.status();
  }
  return Status::Ok();
}

Status CnnOptions::Validate() const {
  if (feature_output.empty()) return InvalidArgument("cnn_feature_output must name an output");
  if (feature_dim == 0) return InvalidArgument("cnn_feature_dim must be at least 1");
  if (!(std::isfinite(gem_power) && gem_power > 0)) {
    return InvalidArgument("the generalised mean's power must be a number above 0");
  }
  if (!(std::isfinite(scale) && scale > 0)) {
    return InvalidArgument("the pixel scale must be a number above 0");
  }
  for (int c = 0; c < 3; ++c) {
    if (!std::isfinite(mean[c]) || !(std::isfinite(std[c]) && std[c] > 0)) {
      return InvalidArgument("the channel means must be numbers and the deviations above 0");
    }
  }
  if (threads < 0) return InvalidArgument("cnn_threads must be >= 0 (0 = the libraries' default)");
  return render.Validate();
}

}  // namespace orthonet
