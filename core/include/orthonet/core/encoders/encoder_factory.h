// Builds the configured encoder from plain settings (so server and tools share one spelling).
#pragma once

#include <memory>
#include <string>

#include "orthonet/core/encoders/cnn_encoder.h"
#include "orthonet/core/encoders/encoder.h"
#include "orthonet/core/encoders/good_descriptor.h"
#include "orthonet/core/encoders/vfh_encoder.h"

namespace orthonet {

struct EncoderSettings {
  std::string kind = "good";  // "good", "cnn" or "vfh"
  GoodOptions good;
  CnnOptions cnn;
  VfhOptions vfh;
};

StatusOr<std::unique_ptr<Encoder>> MakeEncoder(const EncoderSettings& settings);

// "author" | "per-axis"
StatusOr<GoodSignRule> ParseGoodSignRule(const std::string& name);

}  // namespace orthonet
