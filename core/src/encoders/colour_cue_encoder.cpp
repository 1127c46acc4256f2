#include "orthonet/core/encoders/colour_cue_encoder.h"

#include <sstream>

#include "orthonet/core/encoders/cnn_encoder.h"
#include "orthonet/core/encoders/colour_histogram.h"
#include "orthonet/core/encoders/colour_view.h"
#include "orthonet/core/geometry/stored_frames.h"
#include "orthonet/core/memory/vote_rule.h"

namespace orthonet {
namespace {

// The shape encoder's staged object with the object's colour histogram or colour view, made on
// the caller's thread.
struct StagedWithColour final : StagedObject {
  std::unique_ptr<StagedObject> shape;
  Descriptor histogram;
  cv::Mat image;  // empty: no colour
};

}  // namespace

const char* ColourCueName(ColourCue cue) {
  return cue == ColourCue::kImage ? "image" : "histogram";
}

std::optional<ColourCue> ParseColourCue(const std::string& name) {
  if (name == "image") return ColourCue::kImage;
  if (name == "histogram") return ColourCue::kHistogram;
  return std::nullopt;
}

StatusOr<std::unique_ptr<Encoder>> ColourCueEncoder::Make(std::unique_ptr<Encoder> shape,
                                                          ColourCue cue, float weight) {
  const auto* cnn = dynamic_cast<const CnnEncoder*>(shape.get());
  if (cue == ColourCue::kImage && !cnn) {
    return InvalidArgument(
        "colour_cue image needs the cnn encoder (use histogram, or "
        "colour_weight 0)");
  }
  return std::unique_ptr<Encoder>(new ColourCueEncoder(std::move(shape), cnn, cue, weight));
}

ColourCueEncoder::ColourCueEncoder(std::unique_ptr<Encoder> shape, const CnnEncoder* cnn,
                                   ColourCue cue, float weight)
    : shape_(std::move(shape)), cnn_(cnn), cue_(cue), weight_(weight) {}

std::string ColourCueEncoder::fingerprint() const {
  std::ostringstream os;
  os << shape_->fingerprint() << "+colour:";
  if (cue_ == ColourCue::kImage) {
    os << "image-v1";
  } else {
    os << "hsv" << kColourHues << "x" << kColourSaturations << "+" << kColourGreys;
  }
  os << ",w=" << weight_;
  return os.str();
}

std::size_t ColourCueEncoder::cue_dimension() const {
  return cue_ == ColourCue::kImage ? cnn_->options().feature_dim : kColourBins;
}

NeighbourRule ColourCueEncoder::default_neighbour_rule() const {
  return shape_->default_neighbour_rule();
}

StoredFrames ColourCueEncoder::default_stored_frames() const {
  return shape_->default_stored_frames();
}

StatusOr<Descriptor> ColourCueEncoder::Encode(const PreparedObject& object) const {
  return EncodeOneByStaging(*this, object);
}

StatusOr<std::vector<Descriptor>> ColourCueEncoder::EncodeBatch(
    std::span<const PreparedObject* const> objects) const {
  return EncodeByStaging(*this, objects);
}

StatusOr<std::unique_ptr<StagedObject>> ColourCueEncoder::Stage(
    const PreparedObject& object) const {
  StatusOr<std::unique_ptr<StagedObject>> shape = shape_->Stage(object);
  if (!shape.ok()) return shape.status();
  auto staged = std::make_unique<StagedWithColour>();
  staged->shape = std::move(shape).value();
  if (cue_ == ColourCue::kImage) {
    const RenderOptions& render = cnn_->options().render;
    staged->image = RenderColourView(object.cloud, render.resolution, render.margin);
  } else {
    staged->histogram = ColourHistogram(object.cloud, weight_);
  }
  return std::unique_ptr<StagedObject>(std::move(staged));
}

StatusOr<std::vector<Descriptor>> ColourCueEncoder::EncodeStaged(
    std::span<const StagedObject* const> objects) const {
  std::vector<const StagedWithColour*> mine;
  std::vector<const StagedObject*> shapes;
  for (const StagedObject* o : objects) {
    const auto* s = dynamic_cast<const StagedWithColour*>(o);
    if (!s) return Internal("an object staged by another encoder");
    mine.push_back(s);
    shapes.push_back(s->shape.get());
  }
  StatusOr<std::vector<Descriptor>> d = shape_->EncodeStaged(shapes);
  if (!d.ok()) return d.status();
  if (d->size() != objects.size()) return Internal("the shape encoder lost objects");
  if (cue_ == ColourCue::kHistogram) {
    for (std::size_t i = 0; i < objects.size(); ++i) {
      (*d)[i].insert((*d)[i].end(), mine[i]->histogram.begin(), mine[i]->histogram.end());
    }
    return d;
  }
  std::vector<cv::Mat> images;
  for (const StagedWithColour* s : mine) {
    if (!s->image.empty()) images.push_back(s->image);
  }
  cv::Mat features;
  if (!images.empty()) {
    StatusOr<cv::Mat> f = cnn_->Forward(images, cnn_->options().feature_output);
    if (!f.ok()) return f.status();
    features = std::move(f).value();
  }
  const std::size_t dim = cue_dimension();
  int row = 0;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    Descriptor& out = (*d)[i];
    const std::size_t at = out.size();
    out.resize(at + dim, 0.0f);
    if (mine[i]->image.empty()) continue;
    const float* f = features.ptr<float>(row++);
    // Scaled by the weight: chi-squared scales with its values, so the cue's distance is the
    // weight times the features' own.
    for (std::size_t k = 0; k < dim; ++k) out[at + k] = weight_ * std::max(f[k], 0.0f);
  }
  return d;
}

const Encoder& ShapeEncoder(const Encoder& encoder) {
  const auto* colour = dynamic_cast<const ColourCueEncoder*>(&encoder);
  return colour ? colour->shape() : encoder;
}

}  // namespace orthonet
