#include "orthonet/core/encoders/encoder_factory.h"

#include <cmath>

#include "orthonet/core/encoders/colour_cue_encoder.h"
#include "orthonet/core/status_macros.h"

namespace orthonet {

StatusOr<GoodSignRule> ParseGoodSignRule(const std::string& name) {
  if (name == "author") return GoodSignRule::kAuthor;
  if (name == "per-axis") return GoodSignRule::kPerAxis;
  return InvalidArgument("unknown GOOD sign rule '" + name + "' (use author or per-axis)");
}

namespace {

StatusOr<std::unique_ptr<Encoder>> MakeShapeEncoder(const EncoderSettings& settings) {
  if (settings.kind == "good") {
    return std::unique_ptr<Encoder>(std::make_unique<GoodEncoder>(settings.good));
  }
  if (settings.kind == "vfh")
    return std::unique_ptr<Encoder>(std::make_unique<VfhEncoder>(settings.vfh));
  if (settings.kind == "cnn") {
    StatusOr<std::unique_ptr<CnnEncoder>> cnn = CnnEncoder::Load(settings.cnn);
    if (!cnn.ok()) return cnn.status();
    return std::unique_ptr<Encoder>(std::move(cnn).value());
  }
  return InvalidArgument("unknown encoder '" + settings.kind + "' (available: good, cnn, vfh)");
}

}  // namespace

StatusOr<std::unique_ptr<Encoder>> MakeEncoder(const EncoderSettings& settings) {
  if (Status s = settings.Validate(); !s.ok()) return s;
  ORTHONET_ASSIGN_OR_RETURN(std::unique_ptr<Encoder> shape, MakeShapeEncoder(settings));
  if (settings.colour_weight == 0) return shape;
  return ColourCueEncoder::Make(std::move(shape), settings.colour_cue, settings.colour_weight);
}

Status EncoderSettings::Validate() const {
  if (!(std::isfinite(colour_weight) && colour_weight >= 0 && colour_weight <= kMaxColourWeight)) {
    return InvalidArgument("colour_weight must be a number from 0 to " +
                           std::to_string(static_cast<int>(kMaxColourWeight)) + " (0: shape only)");
  }
  // Every encoder's daemon renders views for GetViewImages with these options.
  if (Status s = cnn.render.Validate(); !s.ok()) return s;
  if (kind == "good") return good.Validate();
  if (kind == "vfh") return vfh.Validate();
  if (kind == "cnn") return cnn.Validate();
  return InvalidArgument("unknown encoder '" + kind + "' (available: good, cnn, vfh)");
}

}  // namespace orthonet
