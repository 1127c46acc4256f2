#include "orthonet/core/images/png.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <random>

#include <opencv2/core.hpp>

#include "shared_data.h"

namespace orthonet {
namespace {

cv::Mat RandomImage(int rows, int cols, int type, unsigned seed) {
  cv::Mat image(rows, cols, type);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  for (std::size_t i = 0; i < image.total() * image.elemSize(); ++i) {
    image.data[i] = static_cast<std::uint8_t>(byte(rng));
  }
  return image;
}

bool SamePixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

TEST(Png, GreyAndBgrImagesComeBackExactly) {
  for (int type : {CV_8UC1, CV_8UC3}) {
    const cv::Mat image = RandomImage(37, 53, type, 7);
    StatusOr<std::string> png = EncodePng(image);
    ASSERT_TRUE(png.ok()) << png.status().message();
    EXPECT_EQ(png->substr(1, 3), "PNG");
    StatusOr<cv::Mat> back = DecodePng(*png);
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_TRUE(SamePixels(image, *back)) << "type " << type;
  }
}

TEST(Png, ARegionOfALargerImageIsEncodedWithItsOwnRowsOnly) {
  const cv::Mat whole = RandomImage(40, 60, CV_8UC3, 11);
  const cv::Mat region = whole(cv::Rect(5, 3, 21, 17));  // rows are 60 pixels apart
  StatusOr<cv::Mat> back = DecodePng(EncodePng(region).value());
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_TRUE(SamePixels(region.clone(), *back));
}

TEST(Png, ColourIsStoredAsRgbAndReadBackAsBgr) {
  cv::Mat blue(1, 1, CV_8UC3, cv::Scalar(255, 0, 0));  // B, G, R
  const std::string png = EncodePng(blue).value();
  StatusOr<cv::Mat> back = DecodePng(png);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->at<cv::Vec3b>(0, 0), cv::Vec3b(255, 0, 0));
}

TEST(Png, ASharedPhotographDecodesToItsSizeAndColour) {
  std::ifstream file(testing::SharedPath("models/testdata/chelsea.png"), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  ASSERT_FALSE(bytes.empty());
  StatusOr<cv::Mat> image = DecodePng(bytes);
  ASSERT_TRUE(image.ok()) << image.status().message();
  EXPECT_EQ(image->cols, 451);
  EXPECT_EQ(image->rows, 300);
  EXPECT_EQ(image->type(), CV_8UC3);
  // Re-encoded and read again: the same pixels (nothing is lost on the way).
  EXPECT_TRUE(SamePixels(*image, DecodePng(EncodePng(*image).value()).value()));
}

TEST(Png, OtherImageTypesAndBytesThatAreNotAPngAreRefusedWithAReason) {
  for (int type : {CV_16UC1, CV_32FC1, CV_8UC4}) {
    StatusOr<std::string> png = EncodePng(cv::Mat(4, 4, type, cv::Scalar::all(1)));
    EXPECT_EQ(png.status().code(), StatusCode::kInvalidArgument) << type;
  }
  EXPECT_EQ(EncodePng(cv::Mat()).status().code(), StatusCode::kInvalidArgument);
  StatusOr<cv::Mat> garbage = DecodePng("not a png at all");
  EXPECT_EQ(garbage.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(garbage.status().message().find("not a PNG"), std::string::npos);
  const std::string png = EncodePng(RandomImage(8, 8, CV_8UC1, 3)).value();
  StatusOr<cv::Mat> cut = DecodePng(std::string_view(png).substr(0, png.size() / 2));
  EXPECT_EQ(cut.status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace orthonet
