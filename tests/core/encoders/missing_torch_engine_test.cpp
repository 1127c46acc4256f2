// A process whose libtorch CNN engine module cannot be loaded (the orthonet-classifier package
// not installed): cnn_engine auto runs OpenCV DNN and says why, under the same fingerprint, and a
// libtorch engine asked for by name is an actionable FAILED_PRECONDITION. Here, beside the
// classifier's: the module is looked for once per process, before anything else loads it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>

#include "orthonet/core/encoders/cnn_encoder.h"
#include "shared_data.h"

namespace orthonet {
namespace {

CnnOptions WithEngine(CnnEngine engine) {
  CnnOptions o;
  o.model_path = testing::SharedPath("models/mobilenetv2-12-int8-dequant-f32.onnx");
  o.engine = engine;
  return o;
}

TEST(CnnEngineModule, AutoRunsOpenCvAndATorchEngineByNameSaysWhatToInstall) {
  ASSERT_EQ(::setenv("ORTHONET_TORCH_CNN_MODULE", "/nonexistent/liborthonet_torch_cnn.so", 1), 0);
  StatusOr<std::unique_ptr<CnnEncoder>> automatic = CnnEncoder::Load(WithEngine(CnnEngine::kAuto));
  ASSERT_TRUE(automatic.ok()) << automatic.status().ToString();
  EXPECT_EQ((*automatic)->engine(), CnnEngine::kOpenCv);
  EXPECT_THAT((*automatic)->engine_fallback(), ::testing::HasSubstr("orthonet-classifier package"));
  EXPECT_THAT((*automatic)->engine_fallback(), ::testing::HasSubstr("/nonexistent/"));
  StatusOr<std::unique_ptr<CnnEncoder>> opencv = CnnEncoder::Load(WithEngine(CnnEngine::kOpenCv));
  ASSERT_TRUE(opencv.ok());
  EXPECT_EQ((*automatic)->fingerprint(), (*opencv)->fingerprint());
  for (CnnEngine e : {CnnEngine::kTorch, CnnEngine::kTorchBf16}) {
    StatusOr<std::unique_ptr<CnnEncoder>> torch = CnnEncoder::Load(WithEngine(e));
    ASSERT_FALSE(torch.ok()) << CnnEngineName(e);
    EXPECT_EQ(torch.status().code(), StatusCode::kFailedPrecondition);
    EXPECT_THAT(torch.status().message(), ::testing::HasSubstr("orthonet-classifier package"));
    EXPECT_THAT(torch.status().message(), ::testing::HasSubstr("ORTHONET_TORCH_CNN_MODULE"));
  }
}

}  // namespace
}  // namespace orthonet
