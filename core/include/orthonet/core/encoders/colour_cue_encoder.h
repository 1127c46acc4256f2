// ColourCueEncoder: a shape encoder's descriptor with a description of the object's colour
// appended, as the memory's optional cue: views with colour are compared on shape plus
// weight x colour distance, a view without colour on shape alone (DescriptorMatrix). Two cues:
// the points' colour histogram (colour_histogram.h), or the CNN's feature of the object as its
// camera saw it in colour (colour_view.h; CNN encoder only, one more image per object). The
// weight is in the shape encoder's distance units; both chosen by measurement
// (docs/results/colour.md).
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "orthonet/core/encoders/encoder.h"

namespace orthonet {

class CnnEncoder;

enum class ColourCue { kHistogram, kImage };
const char* ColourCueName(ColourCue cue);
std::optional<ColourCue> ParseColourCue(const std::string& name);

class ColourCueEncoder final : public Encoder {
 public:
  // kImage needs a CnnEncoder as `shape` (INVALID_ARGUMENT otherwise).
  static StatusOr<std::unique_ptr<Encoder>> Make(std::unique_ptr<Encoder> shape, ColourCue cue,
                                                 float weight);

  // The encoder of the shape part (a CnnEncoder's model, options).
  const Encoder& shape() const { return *shape_; }
  ColourCue cue() const { return cue_; }
  float weight() const { return weight_; }

  std::string name() const override { return shape_->name(); }
  std::string fingerprint() const override;
  std::size_t dimension() const override { return shape_->dimension() + cue_dimension(); }
  std::size_t cue_dimension() const override;
  std::string network_engine() const override { return shape_->network_engine(); }
  float default_unknown_distance() const override { return shape_->default_unknown_distance(); }
  NeighbourRule default_neighbour_rule() const override;
  StoredFrames default_stored_frames() const override;

  StatusOr<Descriptor> Encode(const PreparedObject& object) const override;
  StatusOr<std::vector<Descriptor>> EncodeBatch(
      std::span<const PreparedObject* const> objects) const override;
  // Stage: the shape's stage and the colour histogram or image (the caller's thread);
  // EncodeStaged: the shape's, then the colour images through the CNN as one batch.
  StatusOr<std::unique_ptr<StagedObject>> Stage(const PreparedObject& object) const override;
  StatusOr<std::vector<Descriptor>> EncodeStaged(
      std::span<const StagedObject* const> objects) const override;
  Status WarmUp(std::size_t objects, std::stop_token stop) const override {
    return shape_->WarmUp(objects, std::move(stop));
  }

 private:
  ColourCueEncoder(std::unique_ptr<Encoder> shape, const CnnEncoder* cnn, ColourCue cue,
                   float weight);

  std::unique_ptr<Encoder> shape_;
  const CnnEncoder* cnn_;  // shape_ as a CNN (kImage), else null
  ColourCue cue_;
  float weight_;
};

// The shape encoder under a colour cue, or `encoder` itself.
const Encoder& ShapeEncoder(const Encoder& encoder);

}  // namespace orthonet
