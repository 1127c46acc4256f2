#include "orthonet/core/encoders/encoder_keys.h"

#include "orthonet/core/encoders/view_renderer.h"
#include "orthonet/core/status_macros.h"

namespace orthonet {

const std::vector<EncoderKey>& EncoderKeys() {
  using E = settings::KeysOf<EncoderSettings>;
  using settings::Str;
  static const std::vector<EncoderKey> keys = {
      E::Number<int>(
          "good_bins",
          "GOOD histogram bins per side, 1 to 64, checked when GOOD is the encoder (descriptor "
          "size 3*n*n)",
          [](EncoderSettings& s) -> int& { return s.good.bins; }),
      E::Number<float>("good_threshold", "GOOD sign threshold, cloud units",
                       [](EncoderSettings& s) -> float& { return s.good.sign_threshold; }),
      E::Number<float>("good_margin", "GOOD grid margin added to the largest box edge, cloud units",
                       [](EncoderSettings& s) -> float& { return s.good.margin; }),
      E::Enum<GoodSignRule>(
          "good_sign_rule", "per-axis (rotation invariant) or author (PCL PR #1907)",
          [](EncoderSettings& s) -> GoodSignRule& { return s.good.sign_rule; },
          "per-axis or author", ParseGoodSignRule,
          [](GoodSignRule r) {
            return std::string(r == GoodSignRule::kAuthor ? "author" : "per-axis");
          }),
      E::Text(
          "cnn_feature_output",
          "name of the model's feature output (a spatial map is averaged over its positions)",
          [](EncoderSettings& s) -> std::string& { return s.cnn.feature_output; },
          "an output name"),
      E::Number<std::size_t>("cnn_feature_dim", "size of that output",
                             [](EncoderSettings& s) -> std::size_t& { return s.cnn.feature_dim; }),
      E::Number<int>("cnn_input", "projection image side = network input, pixels",
                     [](EncoderSettings& s) -> int& { return s.cnn.render.resolution; }),
      E::Enum<ImageKind>(
          "cnn_image", "projection image (density: the best measured)",
          [](EncoderSettings& s) -> ImageKind& { return s.cnn.render.kind; },
          "density, depth, occupancy, composite or shaded", ParseImageKind,
          [](ImageKind k) { return std::string(ImageKindName(k)); }),
      E::CheckedNumber<int>(
          "cnn_normal_neighbours",
          "shaded images: the nearest points whose spread gives each point's normal",
          [](EncoderSettings& s) -> int& { return s.cnn.render.normal_neighbours; },
          "a number from " + Str(kMinNormalNeighbours) + " to " + Str(kMaxNormalNeighbours),
          CheckNormalNeighbours),
      E::Number<float>(
          "cnn_splat", "point disc radius, fraction of the image side",
          [](EncoderSettings& s) -> float& { return s.cnn.render.splat_radius; }, 0.0f, 0.5f),
      E::CheckedNumber<float>(
          "cnn_margin", "blank border on each side of the object, fraction of the image side",
          [](EncoderSettings& s) -> float& { return s.cnn.render.margin; },
          "a number from 0 to " + Str(kMaxMargin), CheckMargin),
      E::Bool("cnn_invert", "true: white background (default), false: black",
              [](EncoderSettings& s) -> bool& { return s.cnn.render.invert; }),
      E::Enum<Pooling>(
          "cnn_pooling", "view pooling: concat (best measured), max (the paper's) or avg",
          [](EncoderSettings& s) -> Pooling& { return s.cnn.pooling; }, "concat, max or avg",
          ParsePooling, [](Pooling p) { return std::string(PoolingName(p)); }),
      E::Number<float>(
          "colour_weight",
          "weight of the colour cue, in the encoder's distance units: views with colour are "
          "compared on shape + weight x colour distance, a view without colour on shape alone; "
          "0: shape only (the default: it helps with objects seen again and hurts with new ones, "
          "docs/results/colour.md)",
          [](EncoderSettings& s) -> float& { return s.colour_weight; }, 0.0f, kMaxColourWeight),
      E::Enum<ColourCue>(
          "colour_cue",
          "what describes a view's colour (with colour_weight > 0): histogram (its points' HSV "
          "histogram) or image (the CNN's feature of the object as its camera saw it; cnn only, "
          "one more image per object)",
          [](EncoderSettings& s) -> ColourCue& { return s.colour_cue; }, "histogram or image",
          [](const std::string& text) -> StatusOr<ColourCue> {
            const std::optional<ColourCue> c = ParseColourCue(text);
            if (!c)
              return InvalidArgument("colour_cue must be image or histogram, got '" + text + "'");
            return *c;
          },
          [](ColourCue c) { return std::string(ColourCueName(c)); }),
      E::Enum<CnnEngine>(
          "cnn_engine",
          "what runs the network: opencv (any ONNX model; the default), torch (libtorch float32, "
          "from the orthonet-classifier package: the same features and fingerprint as opencv, "
          "2.2x as fast on idle cores, slow in the tail when other processes load them), "
          "torch-bf16 (bfloat16: faster still, its own fingerprint) or auto (torch where its "
          "module loads, else opencv); docs/results/speed.md",
          [](EncoderSettings& s) -> CnnEngine& { return s.cnn.engine; },
          "auto, opencv, torch or torch-bf16", ParseCnnEngine,
          [](CnnEngine e) { return std::string(CnnEngineName(e)); }),
      E::Number<int>("cnn_threads", "CNN threads (OpenCV DNN's or libtorch's); 0 = all cores",
                     [](EncoderSettings& s) -> int& { return s.cnn.threads; })};
  return keys;
}

}  // namespace orthonet
