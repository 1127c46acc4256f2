// The colour cue: the points' HSV histogram, the camera's colour view, the encoder that appends
// either to a shape descriptor (the image cue on the real MobileNet-v2), and the memory comparing
// the cue only where both sides have one.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <span>

#include "orthonet/core/encoders/colour_cue_encoder.h"
#include "orthonet/core/encoders/colour_histogram.h"
#include "orthonet/core/encoders/colour_view.h"
#include "orthonet/core/encoders/encoder_factory.h"
#include "orthonet/core/geometry/prepared_object.h"
#include "orthonet/core/memory/descriptor_matrix.h"
#include "orthonet/core/memory/instance_memory.h"
#include "shared_data.h"

namespace orthonet {
namespace {

using ::testing::HasSubstr;

// A 10 x 10 patch of points 1 m in front of the camera, all of one colour (or none).
PointCloud Patch(std::optional<std::array<std::uint8_t, 3>> colour, float z = 1.0f) {
  PointCloud c;
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 10; ++j) {
      c.points.emplace_back(0.01f * static_cast<float>(i), 0.01f * static_cast<float>(j),
                            z + 0.001f * static_cast<float>(i * j));
      if (colour) c.rgb.push_back(*colour);
    }
  }
  return c;
}

TEST(ColourHistogram, SumsToTheWeightAndIsZeroWithoutColour) {
  const Descriptor red = ColourHistogram(Patch(std::array<std::uint8_t, 3>{200, 20, 20}), 5.0f);
  ASSERT_EQ(red.size(), kColourBins);
  EXPECT_NEAR(std::accumulate(red.begin(), red.end(), 0.0f), 5.0f, 1e-4f);
  const Descriptor none = ColourHistogram(Patch(std::nullopt), 5.0f);
  EXPECT_EQ(std::accumulate(none.begin(), none.end(), 0.0f), 0.0f);
  // Red and blue fall in different hue bins; white in a grey bin.
  const Descriptor blue = ColourHistogram(Patch(std::array<std::uint8_t, 3>{20, 20, 200}), 5.0f);
  const Descriptor white = ColourHistogram(Patch(std::array<std::uint8_t, 3>{250, 250, 250}), 1);
  float overlap = 0;
  for (std::size_t i = 0; i < kColourBins; ++i) overlap += std::min(red[i], blue[i]);
  EXPECT_LT(overlap, 1e-4f);
  EXPECT_NEAR(white.back(), 1.0f, 1e-5f);
}

TEST(ColourView, DrawsThePointsColoursOnWhiteAndNothingWithoutColour) {
  EXPECT_TRUE(RenderColourView(Patch(std::nullopt), 64, 0.2f).empty());
  const cv::Mat image = RenderColourView(Patch(std::array<std::uint8_t, 3>{0, 200, 0}), 64, 0.2f);
  ASSERT_EQ(image.rows, 64);
  ASSERT_EQ(image.type(), CV_8UC3);
  EXPECT_EQ(image.at<cv::Vec3b>(32, 32), cv::Vec3b(0, 200, 0));    // BGR: the patch's green
  EXPECT_EQ(image.at<cv::Vec3b>(1, 1), cv::Vec3b(255, 255, 255));  // the margin stays white
}

TEST(DescriptorMatrix, ComparesTheCueOnlyWhereBothSidesHaveOne) {
  // Two shape values, then a cue of two.
  for (DescriptorPrecision p : {DescriptorPrecision::kFloat32, DescriptorPrecision::kFloat16}) {
    DescriptorMatrix m(4, p, 2);
    m.Append(std::vector<float>{1, 1, 1, 0});  // with a cue
    m.Append(std::vector<float>{1, 1, 0, 0});  // without
    float d[2];
    m.Distances(DistanceKind::kChiSquared, std::vector<float>{1, 1, 0, 1}, 0, 2, d);
    EXPECT_FLOAT_EQ(d[0], 1.0f);  // shape 0, cue: 1/2 (1 + 1)
    EXPECT_FLOAT_EQ(d[1], 0.0f);  // shape alone
    m.Distances(DistanceKind::kChiSquared, std::vector<float>{1, 1, 0, 0}, 0, 2, d);
    EXPECT_FLOAT_EQ(d[0], 0.0f);  // the query has none: shape alone
    m.CopyRow(1, 0);
    m.PopBack();
    m.Distances(DistanceKind::kChiSquared, std::vector<float>{1, 1, 0, 1}, 0, 1, d);
    EXPECT_FLOAT_EQ(d[0], 0.0f);  // the moved row keeps its "no cue"
  }
}

TEST(InstanceMemory, AViewWithoutColourIsComparedOnShapeAlone) {
  InstanceMemory m(3, DistanceKind::kChiSquared, {}, 1, 1);
  m.Add(1, "red", std::vector<float>{1, 1, 2});
  m.Add(2, "grey", std::vector<float>{1, 2, 0});  // no colour
  // A query of another colour: the coloured view pays for the colour, the other is compared on
  // shape alone (1/2 x 1/3).
  const Classification c = m.Classify(std::vector<float>{1, 1, 0.01f}, 2, 0);
  EXPECT_EQ(c.category, "grey");
  EXPECT_NEAR(c.distance, 1.0f / 6, 1e-5f);
  ASSERT_EQ(c.candidates.size(), 2u);
  EXPECT_NEAR(c.candidates[1].distance, 0.5f * (2 - 0.01f) * (2 - 0.01f) / 2.01f, 1e-4f);
}

TEST(ColourCueEncoder, AppendsTheCueAndZerosWithoutColour) {
  EncoderSettings s;
  s.kind = "good";
  s.colour_weight = 2.0f;
  s.colour_cue = ColourCue::kHistogram;
  StatusOr<std::unique_ptr<Encoder>> e = MakeEncoder(s);
  ASSERT_TRUE(e.ok()) << e.status().message();
  EncoderSettings plain_settings;
  plain_settings.kind = "good";
  StatusOr<std::unique_ptr<Encoder>> shape = MakeEncoder(plain_settings);
  ASSERT_TRUE(shape.ok());
  EXPECT_EQ((*e)->dimension(), (*shape)->dimension() + kColourBins);
  EXPECT_EQ((*e)->cue_dimension(), kColourBins);
  EXPECT_THAT((*e)->fingerprint(), HasSubstr((*shape)->fingerprint() + "+colour:hsv"));
  EXPECT_EQ(&ShapeEncoder(**shape), shape->get());
  for (bool colour : {true, false}) {
    StatusOr<PreparedObject> o = PrepareObject(
        Patch(colour ? std::optional(std::array<std::uint8_t, 3>{200, 20, 20}) : std::nullopt),
        ValidationLimits{});
    ASSERT_TRUE(o.ok()) << o.status().message();
    StatusOr<Descriptor> d = (*e)->Encode(*o);
    StatusOr<Descriptor> plain = (*shape)->Encode(*o);
    ASSERT_TRUE(d.ok() && plain.ok());
    ASSERT_EQ(d->size(), (*e)->dimension());
    EXPECT_TRUE(std::equal(plain->begin(), plain->end(), d->begin()));
    const float cue = std::accumulate(d->end() - kColourBins, d->end(), 0.0f);
    EXPECT_NEAR(cue, colour ? 2.0f : 0.0f, 1e-4f);
  }
  // The image cue needs the CNN; a weight must be a number >= 0.
  s.colour_cue = ColourCue::kImage;
  EXPECT_THAT(MakeEncoder(s).status().message(), HasSubstr("needs the cnn encoder"));
  s.colour_weight = -1.0f;
  EXPECT_EQ(MakeEncoder(s).status().code(), StatusCode::kInvalidArgument);
}

// The image cue on the real MobileNet-v2: the CNN's feature of the colour view is appended times
// the weight, a batch gives each object the answer it gets alone, a view without colour gets
// zeros, and two colours of one shape are farther apart than one colour moved. ("RealCnn" in the
// name keeps it out of CI's valgrind run, as the other tests on the real network.)
TEST(ColourCueEncoder, OnTheRealCnnTheImageCueIsTheFeatureOfTheColourView) {
  EncoderSettings s;
  s.kind = "cnn";
  s.cnn.model_path = testing::SharedPath("models/mobilenetv2-12-int8-dequant-f32.onnx");
  s.colour_cue = ColourCue::kImage;
  s.colour_weight = 2.0f;
  StatusOr<std::unique_ptr<Encoder>> e = MakeEncoder(s);
  ASSERT_TRUE(e.ok()) << e.status().message();
  const std::size_t shape = ShapeEncoder(**e).dimension(), cue = (*e)->cue_dimension();
  EXPECT_EQ(cue, s.cnn.feature_dim);
  EXPECT_EQ((*e)->dimension(), shape + cue);
  EXPECT_THAT((*e)->fingerprint(), HasSubstr("+colour:image-v1,w=2"));
  auto prepared = [](std::optional<std::array<std::uint8_t, 3>> colour, float shift) {
    PointCloud c;
    for (int i = 0; i < 30; ++i) {
      for (int j = 0; j < 30; ++j) {
        const float x = 0.004f * static_cast<float>(i - 15),
                    y = 0.004f * static_cast<float>(j - 15);
        c.points.emplace_back(x + shift, y, 0.6f - 0.5f * (x * x + y * y) / 0.06f);
        if (colour)
          c.rgb.push_back((i / 5 + j / 5) % 2 ? *colour
                                              : std::array<std::uint8_t, 3>{250, 250, 250});
      }
    }
    StatusOr<PreparedObject> o = PrepareObject(std::move(c), ValidationLimits{});
    EXPECT_TRUE(o.ok()) << o.status().message();
    return std::move(o).value();
  };
  const PreparedObject red = prepared(std::array<std::uint8_t, 3>{200, 20, 20}, 0);
  const PreparedObject red_moved = prepared(std::array<std::uint8_t, 3>{200, 20, 20}, 0.01f);
  const PreparedObject blue = prepared(std::array<std::uint8_t, 3>{20, 20, 200}, 0);
  const PreparedObject grey = prepared(std::nullopt, 0);
  const PreparedObject* all[] = {&red, &red_moved, &blue, &grey};
  StatusOr<std::vector<Descriptor>> batch = (*e)->EncodeBatch(all);
  ASSERT_TRUE(batch.ok()) << batch.status().message();
  ASSERT_EQ(batch->size(), 4u);
  StatusOr<Descriptor> alone = (*e)->Encode(blue);
  ASSERT_TRUE(alone.ok());
  ASSERT_EQ(alone->size(), shape + cue);
  for (std::size_t k = 0; k < alone->size(); ++k) {
    ASSERT_NEAR((*batch)[2][k], (*alone)[k], 1e-3f * (1 + std::abs((*alone)[k]))) << k;
  }
  auto cue_of = [&](const Descriptor& d) { return std::span<const float>(d).subspan(shape); };
  auto sum = [](std::span<const float> v) { return std::accumulate(v.begin(), v.end(), 0.0f); };
  EXPECT_GT(sum(cue_of((*batch)[0])), 0.0f);
  EXPECT_EQ(sum(cue_of((*batch)[3])), 0.0f);
  const float same = ComputeDistance(DistanceKind::kChiSquared, cue_of((*batch)[0]).data(),
                                     cue_of((*batch)[1]).data(), cue);
  const float other = ComputeDistance(DistanceKind::kChiSquared, cue_of((*batch)[0]).data(),
                                      cue_of((*batch)[2]).data(), cue);
  EXPECT_LT(same, other);
}

}  // namespace
}  // namespace orthonet
