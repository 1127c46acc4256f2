// Builds the configured encoder from plain settings (so server and tools share one spelling).
#pragma once

#include "orthonet/core/status.h"

#include <memory>
#include <string>

#include "orthonet/core/encoders/cnn_encoder.h"
#include "orthonet/core/encoders/colour_cue_encoder.h"
#include "orthonet/core/encoders/encoder.h"
#include "orthonet/core/encoders/good_descriptor.h"
#include "orthonet/core/encoders/vfh_encoder.h"

namespace orthonet {

// The largest colour_weight: far above any measured use (40), and low enough that a weighted
// cue's chi-squared terms stay finite in float32 (beyond ~1e19 they overflowed to infinity).
constexpr float kMaxColourWeight = 1e6f;

struct EncoderSettings {
  std::string kind = "good";  // "good", "cnn" or "vfh"
  GoodOptions good;
  CnnOptions cnn;
  VfhOptions vfh;
  // The colour cue's weight (ColourCueEncoder) in the encoder's distance units; 0 = shape only,
  // the default: the image cue helps where taught objects come back and hurts on new instances
  // (docs/results/colour.md), so it is the deployment's choice.
  float colour_weight = 0;
  ColourCue colour_cue = ColourCue::kHistogram;

  // OK when every field is in its range; else INVALID_ARGUMENT naming the setting (as orthonetd
  // calls it) and what it accepts.
  Status Validate() const;
};

StatusOr<std::unique_ptr<Encoder>> MakeEncoder(const EncoderSettings& settings);

// "author" | "per-axis"
StatusOr<GoodSignRule> ParseGoodSignRule(const std::string& name);

}  // namespace orthonet
