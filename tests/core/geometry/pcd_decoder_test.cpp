// PCD decoding through PCL's reader: binary, binary_compressed and ASCII are read; malformed or
// hostile bytes are refused with INVALID_ARGUMENT, never a crash.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "orthonet/core/geometry/pcd_decoder.h"
#include "shared_data.h"

namespace orthonet {
namespace {

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

constexpr const char* kAsciiHeader =
    "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
    "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n";

TEST(PcdDecoder, ReadsBinary) {
  StatusOr<PointCloud> c = DecodePcd(ReadFile(testing::ModelNetPath("chair/test/chair_0890.pcd")));
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->size(), 1024u);
}

TEST(PcdDecoder, ReadsBinaryCompressed) {
  StatusOr<PointCloud> c = DecodePcd(ReadFile(testing::SharedPath("golden/good/milk.pcd")));
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->size(), 13704u);
}

TEST(PcdDecoder, ReadsAscii) {
  StatusOr<PointCloud> c = DecodePcd(std::string(kAsciiHeader) + "1 2 3\n4 5 6\n-7 8.5 9\n");
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  ASSERT_EQ(c->size(), 3u);
  EXPECT_EQ(c->points[2], Eigen::Vector3f(-7, 8.5f, 9));
}

// Colour as pcl::PointXYZRGB packs it: rgba as UINT32 0xAARRGGBB, rgb as UINT32 (or FLOAT32
// with the same bits).
TEST(PcdDecoder, ReadsColourFromRgbaAndRgbFields) {
  StatusOr<PointCloud> rgba = DecodePcd(
      "VERSION 0.7\nFIELDS x y z rgba\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 2\n"
      "HEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3 4294934528\n4 5 6 660510\n");
  ASSERT_TRUE(rgba.ok()) << rgba.status().ToString();
  ASSERT_EQ(rgba->rgb.size(), 2u);
  EXPECT_EQ(rgba->rgb[0], (std::array<std::uint8_t, 3>{255, 128, 0}));  // 0xFFFF8000
  EXPECT_EQ(rgba->rgb[1], (std::array<std::uint8_t, 3>{10, 20, 30}));   // 0x000A141E
  EXPECT_EQ(rgba->points[1], Eigen::Vector3f(4, 5, 6));
  StatusOr<PointCloud> rgb = DecodePcd(
      "VERSION 0.7\nFIELDS rgb x y z\nSIZE 4 4 4 4\nTYPE U F F F\nCOUNT 1 1 1 1\nWIDTH 1\n"
      "HEIGHT 1\nPOINTS 1\nDATA ascii\n660510 7 8 9\n");
  ASSERT_TRUE(rgb.ok()) << rgb.status().ToString();
  EXPECT_EQ(rgb->rgb.at(0), (std::array<std::uint8_t, 3>{10, 20, 30}));
  EXPECT_EQ(rgb->points.at(0), Eigen::Vector3f(7, 8, 9));
}

// A colour field PCL cannot read into pcl::PointXYZRGB (three bytes here) leaves every point
// black, as PCL's conversion does; the points are still read.
TEST(PcdDecoder, AColourFieldOfAnotherLayoutGivesBlack) {
  StatusOr<PointCloud> c = DecodePcd(
      "VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 1\nTYPE F F F U\nCOUNT 1 1 1 3\nWIDTH 1\n"
      "HEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3 10 20 30\n");
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->points.at(0), Eigen::Vector3f(1, 2, 3));
  EXPECT_EQ(c->rgb.at(0), (std::array<std::uint8_t, 3>{0, 0, 0}));
}

// A whole Kinect frame (mOSD learn33: 640 x 480, x y z rgba, binary_compressed) decodes to the
// same points and colours, bit for bit, as through pcl::fromPCLPointCloud2 into a
// pcl::PointXYZRGB cloud, which the decoder used before it read the rows itself: the FNV-1a
// hash of the points' float bytes and then the colours' bytes was taken from that decoder.
TEST(PcdDecoder, AKinectFrameDecodesAsThroughPclsConversion) {
  StatusOr<PointCloud> c = LoadPcdFile(testing::SharedPath("datasets/mosd/learn/learn33.pcd"));
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  ASSERT_EQ(c->size(), 640u * 480u);
  EXPECT_EQ(c->width, 640u);
  EXPECT_EQ(c->height, 480u);
  ASSERT_EQ(c->rgb.size(), c->size());
  std::size_t finite = 0;
  for (const auto& p : c->points) finite += p.allFinite();
  EXPECT_EQ(finite, 179131u);
  std::uint64_t hash = 1469598103934665603ull;
  auto mix = [&](const void* data, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      hash ^= static_cast<const unsigned char*>(data)[i];
      hash *= 1099511628211ull;
    }
  };
  for (const auto& p : c->points) mix(p.data(), 12);
  for (const auto& rgb : c->rgb) mix(rgb.data(), 3);
  EXPECT_EQ(hash, 0x24011a42c2f4393cull);
}

TEST(PcdDecoder, RefusesGarbageAndEmpty) {
  EXPECT_EQ(DecodePcd("").status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(DecodePcd("hello, I am not a point cloud").status().code(),
            StatusCode::kInvalidArgument);
  std::string noise(5000, '\0');
  for (std::size_t i = 0; i < noise.size(); ++i) noise[i] = static_cast<char>(i * 131 + 7);
  EXPECT_EQ(DecodePcd(noise).status().code(), StatusCode::kInvalidArgument);
}

TEST(PcdDecoder, RefusesTruncatedBinary) {
  const std::string full = ReadFile(testing::ModelNetPath("chair/test/chair_0890.pcd"));
  for (std::size_t keep : {full.size() - 1, full.size() / 2, std::size_t{171}}) {
    const Status s = DecodePcd(full.substr(0, keep)).status();
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << keep;
    EXPECT_THAT(s.message(), ::testing::HasSubstr("truncated")) << keep;
  }
}

TEST(PcdDecoder, RefusesTruncatedCompressed) {
  const std::string full = ReadFile(testing::SharedPath("golden/good/milk.pcd"));
  EXPECT_EQ(DecodePcd(full.substr(0, 2000)).status().code(), StatusCode::kInvalidArgument);
}

TEST(PcdDecoder, RefusesHugeDeclaredSizeBeforeAllocating) {
  std::string h = kAsciiHeader;
  h.replace(h.find("WIDTH 3"), 7, "WIDTH 4000000000");
  h.replace(h.find("POINTS 3"), 8, "POINTS 4000000000");
  const Status s = DecodePcd(h + "1 2 3\n").status();
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
}

TEST(PcdDecoder, RefusesMissingXyzFields) {
  std::string h = kAsciiHeader;
  h.replace(h.find("FIELDS x y z"), 12, "FIELDS a b c");
  EXPECT_EQ(DecodePcd(h + "1 2 3\n4 5 6\n7 8 9\n").status().code(), StatusCode::kInvalidArgument);
}

TEST(PcdDecoder, MissingFileIsNotFound) {
  EXPECT_EQ(LoadPcdFile("/nonexistent/x.pcd").status().code(), StatusCode::kNotFound);
}

// Found by tests/fuzz/pcd_fuzzer: a header line PCL's reader cannot split made it throw, which
// would have ended orthonetd. It must be a plain INVALID_ARGUMENT.
TEST(PcdDecoder, AHeaderThatMakesPclThrowIsAnError) {
  const unsigned char input[] = {
      0x23, 0x20, 0x2e, 0x50, 0x43, 0x44, 0x20, 0x76, 0x30, 0x2e, 0x37, 0x20, 0x2d, 0x20, 0x50,
      0x6f, 0x44, 0x41, 0x54, 0x41, 0x43, 0x6c, 0x6f, 0x75, 0x64, 0x20, 0x44, 0x61, 0x74, 0x61,
      0x20, 0x66, 0x69, 0x6c, 0x65, 0x20, 0x66, 0x6f, 0x72, 0x6d, 0x61, 0x74, 0x0a, 0x44, 0x41,
      0x54, 0x41, 0x49, 0x4f, 0x44, 0x41, 0x54, 0x41, 0x4e, 0x00, 0x00, 0x02, 0x14, 0x0a, 0x46,
      0x49, 0x45, 0x4c, 0x44, 0x53, 0x20, 0x78, 0x20, 0x79, 0x20, 0x7a, 0x0a, 0x53, 0x49, 0x5a,
      0x45, 0x20, 0x34, 0x20, 0x34, 0x20, 0x34, 0x0a, 0x54, 0x59, 0x50, 0x45, 0x20, 0x46, 0x20,
      0x46, 0x20, 0x46, 0x0a, 0xe0, 0x1c, 0x43, 0x4f, 0x55, 0x4e, 0x54, 0x20, 0x31, 0x20, 0x31,
      0x20, 0x31, 0x0a, 0x57, 0x49, 0x44, 0x54, 0x48, 0x20, 0x31, 0x30, 0x32, 0x34, 0x0a, 0x48,
      0x45, 0x49, 0x47, 0x48, 0x54, 0x20, 0x31, 0x0a, 0x56, 0x49, 0x45, 0x57, 0x50, 0x4f, 0x49,
      0x4e, 0x54, 0x20, 0x30, 0x20, 0x30, 0x20, 0x30, 0x20, 0x31, 0x20, 0x30, 0x20, 0x30, 0x20,
      0x30, 0x0a, 0x50, 0x4f, 0x49, 0x20, 0x34, 0x20, 0x34, 0x20, 0x34, 0x0a, 0x54, 0x59, 0x50,
      0x45, 0x20, 0x46, 0x20, 0x46, 0x20, 0x46, 0x0a, 0xe0, 0x1c, 0x43, 0x4f, 0x54, 0x4e, 0x55,
      0x20, 0x31, 0x20, 0x31, 0x20, 0x31, 0x0a, 0x57, 0x49, 0x44, 0x54, 0x48, 0x20, 0x31, 0x30,
      0x32, 0x34, 0x0a, 0x48, 0x45, 0x49, 0x47, 0x48, 0x54, 0x20, 0x31, 0x0a, 0x56, 0x49, 0x45,
      0x57, 0x50, 0x4f, 0x49, 0x4e, 0x54, 0x20, 0x30, 0x20, 0x30, 0x20, 0x30, 0x20, 0x31, 0x20,
      0x30, 0x20, 0x30, 0x20, 0x30, 0x0a, 0x50, 0x4f, 0x49, 0x4e, 0x54, 0x53, 0x20, 0x31, 0x30,
      0x32, 0x34, 0x0a, 0x44, 0x41, 0x54, 0x41, 0x20, 0x62, 0x69, 0x6e, 0x61, 0x72, 0x79, 0x0a,
      0xe0, 0x1c, 0x0d, 0xc1, 0x6c, 0xe5, 0x11, 0x40, 0x95, 0xce, 0xf5, 0x40, 0x2c, 0x62, 0xa4,
      0x9c,
  };
  StatusOr<PointCloud> c =
      DecodePcd(std::string_view(reinterpret_cast<const char*>(input), sizeof input));
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.status().code(), StatusCode::kInvalidArgument);
}

// Found by tests/fuzz/pcd_fuzzer: "SIZE 4 4 0" made PCL's conversion read past the data (heap
// buffer overflow under ASan). A layout that does not fit a point is refused before PCL sees it.
TEST(PcdDecoder, AFieldLayoutThatDoesNotFitIsRefused) {
  std::string pcd = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 0\nPOINTS 1024\nDATA binary\n";
  pcd += std::string(12 * 1024, '\x11');
  StatusOr<PointCloud> c = DecodePcd(pcd);
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(c.status().message().find("SIZE"), std::string::npos) << c.status().message();
  std::string doubles =
      "VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 20\nHEIGHT 1\n"
      "POINTS 20\nDATA binary\n" +
      std::string(20 * 24, '\0');
  StatusOr<PointCloud> d = DecodePcd(doubles);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("float32"), std::string::npos) << d.status().message();
}

// Found by tests/fuzz/pcd_fuzzer: a SIZE of 4111...1 made PCL size a 2 TB buffer from the header.
// Sizes, counts and the declared body are bounded before PCL allocates anything.
TEST(PcdDecoder, HugeSizesOrCountsAreRefusedBeforeAllocating) {
  const std::string tail =
      "TYPE F F F\nCOUNT 1 1 1\nWIDTH 1024\nHEIGHT 1\nPOINTS 1024\nDATA binary\n" +
      std::string(64, '\x01');
  for (const std::string size_line : {"SIZE 4 4 41111111111111111111\n", "SIZE 4 4 3\n"}) {
    StatusOr<PointCloud> c = DecodePcd("VERSION 0.7\nFIELDS x y z\n" + size_line + tail);
    ASSERT_FALSE(c.ok()) << size_line;
    EXPECT_NE(c.status().message().find("SIZE"), std::string::npos) << c.status().message();
  }
  StatusOr<PointCloud> counts = DecodePcd(
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 99999\nWIDTH 1000000\n"
      "HEIGHT 1\nPOINTS 1000000\nDATA binary\n" +
      std::string(64, '\x01'));
  ASSERT_FALSE(counts.ok());
  EXPECT_NE(counts.status().message().find("refusing to allocate"), std::string::npos)
      << counts.status().message();
}

// Found in review: PCL's reader sets the row length at the WIDTH line from the point size known
// then; a SIZE line after it that shrinks the points made every row after the first be read
// beyond the data. The rows are read as packed.
TEST(PcdDecoder, ASizeLineAfterTheWidthStillReadsEachPoint) {
  std::string pcd =
      "VERSION 0.7\nFIELDS x y z a\nWIDTH 100\nHEIGHT 10\nSIZE 4 4 4 1\nTYPE F F F U\n"
      "COUNT 1 1 1 1\nPOINTS 1000\nDATA binary\n";
  for (int i = 0; i < 1000; ++i) {
    const float xyz[3] = {static_cast<float>(i), 1, 2};
    pcd.append(reinterpret_cast<const char*>(xyz), sizeof xyz);
    pcd.push_back('\x07');
  }
  StatusOr<PointCloud> c = DecodePcd(pcd);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  ASSERT_EQ(c->size(), 1000u);
  for (int i : {0, 99, 100, 999}) {
    EXPECT_EQ(c->points[static_cast<std::size_t>(i)], Eigen::Vector3f(static_cast<float>(i), 1, 2));
  }
}

// Found in review: PCL's reader takes a key by its first letters and reads lines after DATA,
// which the size check did not look at. A POINTSX line counts as POINTS, and nothing after the
// first DATA line (here one that starts with a form feed) reaches PCL's reader.
TEST(PcdDecoder, KeysAreMatchedAsPclMatchesThemAndNothingAfterDataIsRead) {
  StatusOr<PointCloud> prefixed = DecodePcd(
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
      "POINTSX 4000000000\nPOINTS 1\nDATA ascii\n1 2 3\n");
  ASSERT_FALSE(prefixed.ok());
  EXPECT_NE(prefixed.status().message().find("refusing to allocate"), std::string::npos)
      << prefixed.status().message();
  StatusOr<PointCloud> after_data = DecodePcd(
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
      "POINTS 1\n\fDATA ascii\nPOINTS 4000000000\n1 2 3\n");
  if (after_data.ok()) {
    EXPECT_LE(after_data->size(), 1u);
  }
}

}  // namespace
}  // namespace orthonet
