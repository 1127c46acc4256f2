// The projection images: where the object lands in the frame and what the border holds.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "orthonet/core/encoders/view_renderer.h"

namespace orthonet {
namespace {

// Three views whose points cover the whole plane, u and v in [0, 1].
OrthographicViews PlaneFilledWithPoints(int per_side) {
  OrthographicViews views;
  for (int i = 0; i <= per_side; ++i) {
    for (int j = 0; j <= per_side; ++j) {
      const float u = static_cast<float>(i) / per_side, v = static_cast<float>(j) / per_side;
      for (auto& view : views.views) view.push_back({u, v, 0.0f});
    }
  }
  views.side = 1;
  return views;
}

// Columns (or rows) that hold any object pixel: the first and the last.
std::pair<int, int> ObjectSpan(const cv::Mat& image, bool columns) {
  cv::Mat reduced;
  cv::reduce(image, reduced, columns ? 0 : 1, cv::REDUCE_MIN, CV_8U);  // object is dark
  int first = -1, last = -1;
  for (int i = 0; i < static_cast<int>(reduced.total()); ++i) {
    if (reduced.at<std::uint8_t>(i) < 255) {
      if (first < 0) first = i;
      last = i;
    }
  }
  return {first, last};
}

TEST(ViewRenderer, MarginLeavesABlankBorderOfThatFractionOfTheSide) {
  RenderOptions o;
  o.resolution = 150;
  o.splat_radius = 0;  // one pixel per point: the span is exactly the plane's
  o.kind = ImageKind::kOccupancy;
  const OrthographicViews views = PlaneFilledWithPoints(60);
  for (float margin : {0.0f, 0.1f, 0.24f}) {
    o.margin = margin;
    const int border = MarginPixels(o);
    EXPECT_EQ(border, static_cast<int>(std::lround(margin * 150)));
    for (const cv::Mat& image : RenderViews(views, o)) {
      for (bool columns : {true, false}) {
        const auto [first, last] = ObjectSpan(image, columns);
        EXPECT_EQ(first, border) << "margin " << margin;
        EXPECT_EQ(last, 149 - border) << "margin " << margin;
      }
    }
  }
}

TEST(ViewRenderer, DiscsAtTheEdgeOfThePlaneReachIntoTheMarginByTheirRadius) {
  RenderOptions o;
  o.resolution = 150;
  o.splat_radius = 0.03f;  // 5 px (rounded from 4.5)
  o.margin = 0.24f;        // 36 px
  const auto [first, last] = ObjectSpan(RenderViews(PlaneFilledWithPoints(30), o)[0], true);
  EXPECT_EQ(first, 36 - 5);
  EXPECT_EQ(last, 149 - 36 + 5);
}

// Two layers of points over the same square of each plane: one at depth 0.2, one at depth 0.8.
OrthographicViews TwoLayers() {
  OrthographicViews views;
  for (int i = 0; i <= 20; ++i) {
    for (int j = 0; j <= 20; ++j) {
      const float u = 0.25f + 0.025f * i, v = 0.25f + 0.025f * j;
      for (auto& view : views.views) {
        view.push_back({u, v, 0.2f});
        view.push_back({u, v, 0.8f});
      }
    }
  }
  views.side = 1;
  return views;
}

TEST(ViewRenderer, CompositeHoldsDensityAndTheNearestAndFarthestDepthAsItsChannels) {
  RenderOptions o;
  const OrthographicViews views = TwoLayers();
  o.kind = ImageKind::kDensity;
  const std::array<cv::Mat, 3> density = RenderViews(views, o);
  o.kind = ImageKind::kDepth;
  const std::array<cv::Mat, 3> depth = RenderViews(views, o);
  o.kind = ImageKind::kComposite;
  const std::array<cv::Mat, 3> composite = RenderViews(views, o);
  for (int v = 0; v < 3; ++v) {
    ASSERT_EQ(composite[v].type(), CV_8UC3);
    std::vector<cv::Mat> bgr;
    cv::split(composite[v], bgr);
    EXPECT_EQ(cv::norm(bgr[2], density[v], cv::NORM_INF), 0.0) << "red is the density image";
    EXPECT_EQ(cv::norm(bgr[1], depth[v], cv::NORM_INF), 0.0) << "green is the depth image";
    // Inverted grey: the nearest layer (0.2) is darker than the farthest (0.8) in the middle,
    // and the background is white in every channel.
    const int mid = o.resolution / 2;
    EXPECT_LT(bgr[1].at<std::uint8_t>(mid, mid), bgr[0].at<std::uint8_t>(mid, mid));
    EXPECT_EQ(bgr[1].at<std::uint8_t>(mid, mid), std::lround((1.0f - (1.0f - 0.75f * 0.2f)) * 255));
    EXPECT_EQ(bgr[0].at<std::uint8_t>(mid, mid), std::lround((1.0f - (1.0f - 0.75f * 0.8f)) * 255));
    for (const cv::Mat& channel : bgr) EXPECT_EQ(channel.at<std::uint8_t>(0, 0), 255);
  }
}

// Whichever order the points come in, a pixel takes the shade of the nearest point on it.
TEST(ViewRenderer, ShadedImageShowsTheNearestPointsShade) {
  OrthographicViews near_first, far_first;
  for (int i = 0; i <= 20; ++i) {
    for (int j = 0; j <= 20; ++j) {
      const float u = 0.25f + 0.025f * i, v = 0.25f + 0.025f * j;
      const ProjectedPoint near{u, v, 0.2f, 0.2f}, far{u, v, 0.8f, 1.0f};
      for (auto& view : near_first.views) {
        view.push_back(near);
        view.push_back(far);
      }
      for (auto& view : far_first.views) {
        view.push_back(far);
        view.push_back(near);
      }
    }
  }
  RenderOptions o;
  o.kind = ImageKind::kShaded;
  const int mid = o.resolution / 2;
  // Inverted grey of 0.25 + 0.75 x shade: the background white, a surface seen edge-on light grey.
  const auto grey = [](float shade) { return std::lround((1.0f - (0.25f + 0.75f * shade)) * 255); };
  for (const OrthographicViews* views : {&near_first, &far_first}) {
    for (const cv::Mat& image : RenderViews(*views, o)) {
      ASSERT_EQ(image.type(), CV_8UC1);
      EXPECT_EQ(image.at<std::uint8_t>(mid, mid), grey(0.2f));
      EXPECT_EQ(image.at<std::uint8_t>(0, 0), 255);
    }
  }
}

// The projection measures depth from the box face in float: the face's own points can land a hair
// below 0. They are the nearest surface and must show, in every image that draws depth.
TEST(ViewRenderer, PointsAHairInFrontOfTheBoxFaceAreDrawn) {
  OrthographicViews views;
  for (auto& view : views.views) view.push_back({0.5f, 0.5f, -1e-8f});
  views.side = 1;
  RenderOptions o;
  const int mid = o.resolution / 2;
  for (ImageKind kind : {ImageKind::kDepth, ImageKind::kComposite, ImageKind::kShaded}) {
    o.kind = kind;
    for (const cv::Mat& image : RenderViews(views, o)) {
      std::vector<cv::Mat> channels;
      cv::split(image, channels);
      for (const cv::Mat& c : channels) {
        EXPECT_EQ(c.at<std::uint8_t>(mid, mid), 0) << ImageKindName(kind) << ": nearest = black";
      }
    }
  }
}

TEST(ViewRenderer, DescriptionNamesTheMargin) {
  RenderOptions a, b;
  b.margin = a.margin + 0.05f;
  EXPECT_NE(DescribeRender(a), DescribeRender(b));  // part of the encoder fingerprint
}

TEST(ViewRenderer, DescriptionNamesTheNormalNeighboursOfShadedImagesOnly) {
  RenderOptions a, b;
  b.normal_neighbours = a.normal_neighbours + 8;
  EXPECT_EQ(DescribeRender(a), DescribeRender(b)) << "density images read no normals";
  a.kind = b.kind = ImageKind::kShaded;
  EXPECT_NE(DescribeRender(a), DescribeRender(b));
}

}  // namespace
}  // namespace orthonet
