// What a robot's sensor sends, through the real orthonetd and the real C++ client: one real
// Kinect view as xyz, as a PCD file, as a depth image (16-bit millimetres, 32-bit metres, a crop
// with a mask) and as a ROS PointCloud2 with NaNs for the pixels without depth gives the same
// answer and the same pose; the four real Kinect objects are recognized after a move and stray
// points; bad sensor input gets an actionable status and changes nothing.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include <Eigen/Geometry>

#include "daemon_fixture.h"
#include "manifest.h"
#include "orthonet/client/client.h"
#include "orthonet/client/ros_clouds.h"
#include "orthonet/core/geometry/pcd_decoder.h"
#include "shared_data.h"
#include "transforms.h"

namespace orthonet {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

// The Kinect's nominal intrinsics (640 x 480).
constexpr double kFx = 525.0, kFy = 525.0, kCx = 319.5, kCy = 239.5;
constexpr int kWidth = 640, kHeight = 480;

PointCloud KinectView(const std::string& name) {
  StatusOr<PointCloud> c = LoadPcdFile(testing::SharedPath("datasets/kinect_objects/" + name));
  EXPECT_TRUE(c.ok()) << c.status().message();
  return c.ok() ? std::move(c).value() : PointCloud{};
}

// A depth frame made from a real view: each point's pixel keeps the nearest depth, in mm.
struct DepthFrame {
  std::vector<std::uint16_t> mm = std::vector<std::uint16_t>(kWidth * kHeight, 0);
  // The points the frame holds, pixel by pixel in row-major order, as a camera driver would
  // back-project them (float32, metres).
  std::vector<float> xyz;
  int min_u = kWidth, min_v = kHeight, max_u = -1, max_v = -1;
};

DepthFrame Rasterize(const PointCloud& view) {
  DepthFrame f;
  for (const auto& p : view.points) {
    if (!(p.z() > 0)) continue;
    const int u = static_cast<int>(std::lround(kFx * p.x() / p.z() + kCx));
    const int v = static_cast<int>(std::lround(kFy * p.y() / p.z() + kCy));
    if (u < 0 || v < 0 || u >= kWidth || v >= kHeight) continue;
    const auto mm = static_cast<std::uint16_t>(std::lround(p.z() * 1000.0f));
    std::uint16_t& d = f.mm[static_cast<std::size_t>(v) * kWidth + u];
    if (d == 0 || mm < d) d = mm;
  }
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      const std::uint16_t d = f.mm[static_cast<std::size_t>(v) * kWidth + u];
      if (d == 0) continue;
      const float z = static_cast<float>(d) * 0.001f;
      f.xyz.insert(f.xyz.end(), {static_cast<float>((u - kCx) * z / kFx),
                                 static_cast<float>((v - kCy) * z / kFy), z});
      f.min_u = std::min(f.min_u, u);
      f.max_u = std::max(f.max_u, u);
      f.min_v = std::min(f.min_v, v);
      f.max_v = std::max(f.max_v, v);
    }
  }
  return f;
}

std::string Bytes(const void* p, std::size_t n) {
  return std::string(static_cast<const char*>(p), n);
}

v1::PointCloud Xyz(const std::vector<float>& xyz) {
  v1::PointCloud c;
  c.mutable_xyz()->Add(xyz.begin(), xyz.end());
  return c;
}

v1::PointCloud Pcd(const std::vector<float>& xyz) {
  const std::size_t n = xyz.size() / 3;
  std::string pcd = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " +
                    std::to_string(n) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
                    std::to_string(n) + "\nDATA binary\n";
  pcd += Bytes(xyz.data(), xyz.size() * sizeof(float));
  v1::PointCloud c;
  c.set_pcd(pcd);
  return c;
}

v1::DepthImage Intrinsics() {
  v1::DepthImage d;
  d.set_fx(kFx);
  d.set_fy(kFy);
  d.set_cx(kCx);
  d.set_cy(kCy);
  return d;
}

v1::PointCloud Depth16(const DepthFrame& f) {
  v1::PointCloud c;
  *c.mutable_depth() = Intrinsics();
  c.mutable_depth()->set_width(kWidth);
  c.mutable_depth()->set_height(kHeight);
  c.mutable_depth()->set_encoding("16UC1");
  c.mutable_depth()->set_data(Bytes(f.mm.data(), f.mm.size() * 2));
  return c;
}

v1::PointCloud Depth32(const DepthFrame& f) {
  std::vector<float> m(f.mm.size());
  for (std::size_t i = 0; i < m.size(); ++i) m[i] = static_cast<float>(f.mm[i]) * 0.001f;
  v1::PointCloud c = Depth16(f);
  c.mutable_depth()->set_encoding("32FC1");
  c.mutable_depth()->set_data(Bytes(m.data(), m.size() * 4));
  return c;
}

// The object's bounding rectangle, two pixels wider on each side, with a mask of its pixels.
v1::PointCloud DepthCropWithMask(const DepthFrame& f) {
  const int u0 = std::max(0, f.min_u - 2), v0 = std::max(0, f.min_v - 2);
  const int u1 = std::min(kWidth - 1, f.max_u + 2), v1 = std::min(kHeight - 1, f.max_v + 2);
  const int w = u1 - u0 + 1, h = v1 - v0 + 1;
  std::vector<std::uint16_t> crop;
  std::string mask;
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      const std::uint16_t d = f.mm[static_cast<std::size_t>(v) * kWidth + u];
      // Background behind the object in the crop: a far wall, which the mask leaves out.
      crop.push_back(d ? d : std::uint16_t{3000});
      mask.push_back(d ? '\1' : '\0');
    }
  }
  v1::PointCloud c;
  *c.mutable_depth() = Intrinsics();
  c.mutable_depth()->set_width(w);
  c.mutable_depth()->set_height(h);
  c.mutable_depth()->set_encoding("16UC1");
  c.mutable_depth()->set_data(Bytes(crop.data(), crop.size() * 2));
  c.mutable_depth()->set_crop_x(u0);
  c.mutable_depth()->set_crop_y(v0);
  c.mutable_depth()->set_mask(mask);
  return c;
}

// What a ROS driver publishes: organized, NaN where there is no depth, x y z rgb of 4 bytes each
// at offsets 0, 4, 8, 16 (a padded point of 32 bytes, as the openni2 driver's PointXYZRGB).
struct RosField {
  std::string name;
  std::uint32_t offset;
  std::uint8_t datatype;
  std::uint32_t count;
};
struct RosHeader {
  std::string frame_id;
};
struct RosPointCloud2 {  // the fields of sensor_msgs/PointCloud2
  RosHeader header;
  std::uint32_t height = 0, width = 0;
  std::vector<RosField> fields;
  bool is_bigendian = false;
  std::uint32_t point_step = 0, row_step = 0;
  std::vector<std::uint8_t> data;
  bool is_dense = false;
};

RosPointCloud2 OrganizedCloud(const DepthFrame& f) {
  RosPointCloud2 m;
  m.header.frame_id = "camera_depth_optical_frame";
  m.height = kHeight;
  m.width = kWidth;
  m.fields = {{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}, {"rgb", 16, 7, 1}};
  m.point_step = 32;
  m.row_step = 32 * kWidth;
  m.data.assign(std::size_t{m.row_step} * kHeight, 0);
  std::size_t next = 0;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      float p[3] = {nan, nan, nan};
      if (f.mm[static_cast<std::size_t>(v) * kWidth + u]) {
        for (int k = 0; k < 3; ++k) p[k] = f.xyz[3 * next + k];
        ++next;
      }
      std::uint8_t* out = m.data.data() + std::size_t{m.row_step} * v + 32 * u;
      std::memcpy(out, p, sizeof p);
      const std::uint32_t rgb = 0x00a0b0c0;
      std::memcpy(out + 16, &rgb, 4);
    }
  }
  return m;
}

class SensorInputTest : public testing::DaemonFixture {
 protected:
  SensorInputTest() : DaemonFixture("orthonet_sensor") {}
};

TEST_F(SensorInputTest, EveryFormOfTheSameViewGivesTheSameAnswerAndPose) {
  Start();
  const DepthFrame frame = Rasterize(KinectView("bottle.pcd"));
  ASSERT_GT(frame.xyz.size(), 3u * 1000);
  ASSERT_TRUE(client_->Teach("bottle", {Xyz(frame.xyz)}).ok());
  ASSERT_TRUE(client_->Teach("vase", {Xyz(Rasterize(KinectView("vase.pcd")).xyz)}).ok());

  const auto reference = client_->Recognize(Xyz(frame.xyz));
  ASSERT_TRUE(reference.ok()) << reference.status.error_message();
  EXPECT_EQ(reference.response.category(), "bottle");
  const v1::Vector3& at = reference.response.pose().position();

  const std::vector<std::pair<std::string, v1::PointCloud>> forms = {
      {"pcd", Pcd(frame.xyz)},
      {"depth 16UC1", Depth16(frame)},
      {"depth 32FC1", Depth32(frame)},
      {"depth crop with mask", DepthCropWithMask(frame)},
      {"ROS PointCloud2, organized with NaNs", CloudFromRosPointCloud2(OrganizedCloud(frame))},
  };
  for (const auto& [name, cloud] : forms) {
    SCOPED_TRACE(name);
    const auto r = client_->Recognize(cloud);
    ASSERT_TRUE(r.ok()) << r.status.error_message();
    EXPECT_EQ(r.response.category(), "bottle");
    EXPECT_NEAR(r.response.distance(), reference.response.distance(), 1e-4);
    EXPECT_NEAR(r.response.pose().position().x(), at.x(), 1e-5);
    EXPECT_NEAR(r.response.pose().position().y(), at.y(), 1e-5);
    EXPECT_NEAR(r.response.pose().position().z(), at.z(), 1e-5);
    EXPECT_NEAR(r.response.pose().size().x(), reference.response.pose().size().x(), 1e-5);
  }
  // The PointCloud2's header frame travels with it.
  const auto ros = client_->Recognize(CloudFromRosPointCloud2(OrganizedCloud(frame)));
  EXPECT_EQ(ros.response.pose().frame_id(), "camera_depth_optical_frame");
}

TEST_F(SensorInputTest, RealKinectObjectsAreRecognizedAfterAMoveAndStrayPoints) {
  // The daemon's default encoder, the CNN, with the real MobileNet-v2.
  Start({"--encoder", "cnn", "--cnn-model",
         testing::SharedPath("models/mobilenetv2-12-int8-dequant-f32.onnx")});
  const std::vector<std::string> objects = {"bottle", "bowl", "plate", "vase"};
  for (const std::string& o : objects) {
    const PointCloud view = KinectView(o + ".pcd");
    ASSERT_TRUE(client_->Teach(o, {Xyz(CloudToXyz(view))}).ok()) << o;
  }
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> u(-1, 1);
  for (const std::string& o : objects) {
    SCOPED_TRACE(o);
    const PointCloud view = KinectView(o + ".pcd");
    // Turned 40 degrees about the camera's y axis, half a metre away, and 3% of the points
    // leaked from the background 30 cm beside it.
    const Eigen::Matrix3f r = Eigen::AngleAxisf(0.7f, Eigen::Vector3f::UnitY()).toRotationMatrix();
    std::vector<float> xyz;
    Eigen::Vector3f lo = view.points.front(), hi = lo;
    for (const auto& p : view.points) {
      const Eigen::Vector3f q = r * p + Eigen::Vector3f(0.5f, 0, 0);
      xyz.insert(xyz.end(), {q.x(), q.y(), q.z()});
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    const Eigen::Vector3f beside = 0.5f * (lo + hi) + Eigen::Vector3f(0.3f, 0, 0);
    for (std::size_t i = 0; i < view.size() * 3 / 100; ++i) {
      const Eigen::Vector3f q = beside + 0.1f * Eigen::Vector3f(u(rng), u(rng), u(rng));
      xyz.insert(xyz.end(), {q.x(), q.y(), q.z()});
    }
    const auto answer = client_->Recognize(Xyz(xyz));
    ASSERT_TRUE(answer.ok()) << answer.status.error_message();
    EXPECT_EQ(answer.response.category(), o);
  }
}

// The daemon's default CNN and calibrated "unknown": taught five ModelNet10 categories of 20
// views (a category needs 19 to turn an object away), it says "unknown" to many objects of the
// five others and to few of its own, and still returns the candidates.
TEST_F(SensorInputTest, ObjectsOfCategoriesNeverTaughtAreAnsweredUnknown) {
  Start({"--encoder", "cnn", "--cnn-model",
         testing::SharedPath("models/mobilenetv2-12-int8-dequant-f32.onnx")});
  StatusOr<std::vector<ManifestEntry>> manifest =
      ReadManifest(testing::ModelNetPath("manifest.csv"));
  ASSERT_TRUE(manifest.ok());
  auto objects = [&](const std::string& category, const std::string& split, std::size_t n) {
    std::vector<v1::PointCloud> out;
    for (const ManifestEntry& e : *manifest) {
      if (e.category != category || e.split != split || out.size() == n) continue;
      StatusOr<PointCloud> c = LoadPcdFile(e.path);
      EXPECT_TRUE(c.ok());
      out.push_back(Xyz(CloudToXyz(*c)));
    }
    return out;
  };
  const std::vector<std::string> taught = {"bathtub", "bed", "chair", "monitor", "sofa"};
  const std::vector<std::string> never = {"desk", "dresser", "night_stand", "table", "toilet"};
  for (const std::string& c : taught) ASSERT_TRUE(client_->Teach(c, objects(c, "train", 20)).ok());
  const auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_GT(info.response.novelty_threshold(), 1.0f);
  int known_unknown = 0, new_unknown = 0, known_right = 0;
  for (const std::string& c : taught) {
    for (const v1::PointCloud& q : objects(c, "test", 5)) {
      const auto r = client_->Recognize(q);
      ASSERT_TRUE(r.ok());
      known_unknown += !r.response.known();
      known_right += r.response.category() == c;
      EXPECT_GT(r.response.novelty(), 0.0f);
    }
  }
  for (const std::string& c : never) {
    for (const v1::PointCloud& q : objects(c, "test", 5)) {
      const auto r = client_->Recognize(q);
      ASSERT_TRUE(r.ok());
      new_unknown += !r.response.known();
      if (!r.response.known()) {
        EXPECT_EQ(r.response.category(), "unknown");
        EXPECT_GT(r.response.novelty(), info.response.novelty_threshold());
        EXPECT_FALSE(r.response.candidates().empty());
      }
    }
  }
  std::cout << "unknown: " << new_unknown << " of 25 new, " << known_unknown
            << " of 25 known; known right " << known_right << " of 25\n";
  EXPECT_GE(new_unknown, 8);
  EXPECT_LE(known_unknown, 5);
  EXPECT_GE(known_right, 15);
}

// A category taught as many near-identical views of a few objects (turntables of two chairs):
// taught as views of their own, its spread is that of one object, and other chairs look new;
// named (TeachRequest.object), the category holds two objects, too few to turn an object away,
// and its spread is the one between them. The names are stored: a SIGKILL and a restart answer
// the same.
TEST_F(SensorInputTest, ViewsOfOneNamedObjectDoNotMakeItsCategoryTurnAwayOthers) {
  const std::vector<std::string> flags = {
      "--encoder", "cnn", "--cnn-model",
      testing::SharedPath("models/mobilenetv2-12-int8-dequant-f32.onnx")};
  StatusOr<std::vector<ManifestEntry>> manifest =
      ReadManifest(testing::ModelNetPath("manifest.csv"));
  ASSERT_TRUE(manifest.ok());
  auto objects = [&](const std::string& category, const std::string& split, std::size_t n) {
    std::vector<std::vector<float>> out;
    for (const ManifestEntry& e : *manifest) {
      if (e.category != category || e.split != split || out.size() == n) continue;
      StatusOr<PointCloud> c = LoadPcdFile(e.path);
      EXPECT_TRUE(c.ok());
      out.push_back(CloudToXyz(*c));
    }
    return out;
  };
  // 10 frames of one object on a turntable: turned about z by 36 degrees each, with 2 mm noise.
  auto turntable = [](const std::vector<float>& xyz, unsigned seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> noise(0.0f, 0.002f);
    std::vector<v1::PointCloud> frames;
    for (int k = 0; k < 10; ++k) {
      const Eigen::Matrix3f r =
          Eigen::AngleAxisf(0.628318f * static_cast<float>(k), Eigen::Vector3f::UnitZ())
              .toRotationMatrix();
      std::vector<float> turned(xyz.size());
      for (std::size_t i = 0; i < xyz.size(); i += 3) {
        const Eigen::Vector3f p = r * Eigen::Vector3f(xyz[i], xyz[i + 1], xyz[i + 2]);
        for (int d = 0; d < 3; ++d) turned[i + static_cast<std::size_t>(d)] = p[d] + noise(rng);
      }
      frames.push_back(Xyz(turned));
    }
    return frames;
  };
  const std::vector<std::vector<float>> chairs = objects("chair", "train", 2),
                                        tables = objects("table", "train", 2);
  ASSERT_EQ(chairs.size(), 2u);
  ASSERT_EQ(tables.size(), 2u);
  // Each category: 20 views, the fewest that may turn an object away when each is its own.
  auto teach = [&](bool named) {
    for (unsigned o = 0; o < 2; ++o) {
      const std::string n = std::to_string(o);
      for (const auto& [category, xyz] :
           {std::pair{"chair", &chairs[o]}, std::pair{"table", &tables[o]}}) {
        const auto frames = turntable(*xyz, 2 * o + (category[0] == 't'));
        const auto r = named ? client_->TeachObject(category, category + n, frames)
                             : client_->Teach(category, frames);
        ASSERT_TRUE(r.ok()) << r.status.error_message();
      }
    }
  };
  std::vector<std::pair<std::string, v1::PointCloud>> asked;
  for (const std::string c : {"chair", "table"}) {
    for (const std::vector<float>& xyz : objects(c, "test", 8)) asked.emplace_back(c, Xyz(xyz));
  }
  // Unknown answers and right answers over the test objects.
  auto ask = [&]() {
    std::pair<int, int> unknown_right{0, 0};
    for (const auto& [category, cloud] : asked) {
      const auto r = client_->Recognize(cloud);
      EXPECT_TRUE(r.ok()) << r.status.error_message();
      unknown_right.first += !r.response.known();
      unknown_right.second += r.response.category() == category;
    }
    return unknown_right;
  };

  Start(flags);
  teach(false);
  const auto [views_unknown, views_right] = ask();
  const auto as_views = client_->GetCategory("chair");
  ASSERT_TRUE(as_views.ok());
  EXPECT_EQ(as_views.response.category().objects(), 20u);

  daemon_->Kill();
  std::filesystem::remove(dir_ / "memory.db");
  Start(flags);
  // A name longer than 128 characters is refused, and nothing is stored.
  const auto too_long =
      client_->TeachObject("chair", std::string(129, 'c'), turntable(chairs[0], 0));
  EXPECT_EQ(too_long.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(too_long.status.error_message(), HasSubstr("object"));
  teach(true);
  const auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.views(), 40u);
  const auto [named_unknown, named_right] = ask();
  const auto listed = client_->ListCategories();
  ASSERT_TRUE(listed.ok());
  ASSERT_EQ(listed.response.categories_size(), 2);
  EXPECT_EQ(listed.response.categories(0).objects(), 2u);  // chair: chair0 and chair1
  const auto named = client_->GetCategory("table");
  ASSERT_TRUE(named.ok());
  EXPECT_EQ(named.response.category().objects(), 2u);
  EXPECT_EQ(named.response.views(0).object(), "table0");
  EXPECT_EQ(named.response.views(19).object(), "table1");
  std::cout << "of 16 test objects, taught 20 views per category as views: " << views_unknown
            << " unknown, " << views_right << " right; as two named objects: " << named_unknown
            << " unknown, " << named_right << " right\n";
  EXPECT_GT(views_unknown, 0);  // the spread of one object's frames (measured: the line above)
  EXPECT_EQ(named_unknown, 0);
  EXPECT_GT(named_right, views_right);

  daemon_->Kill();
  Start(flags);
  EXPECT_EQ(ask(), std::make_pair(named_unknown, named_right));
  // A complete model and the camera views seen of it are one object.
  const auto modelled = client_->Teach("bed", {Xyz(objects("bed", "train", 1).at(0))}, "", 4);
  ASSERT_TRUE(modelled.ok()) << modelled.status.error_message();
  const auto bed = client_->GetCategory("bed");
  ASSERT_TRUE(bed.ok());
  EXPECT_GT(bed.response.views_size(), 1);
  EXPECT_EQ(bed.response.category().objects(), 1u);
  EXPECT_THAT(bed.response.views(0).object(), StartsWith("model "));
  // Control characters in a name are refused.
  const auto control = client_->TeachObject("bed", std::string("bed\n1"), turntable(chairs[0], 0));
  EXPECT_EQ(control.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

// The colour cue through the daemon: two categories of the same real shape, one red and one
// blue, are told apart by colour; a view without colour is answered on shape, and a Teach may
// mix views with and without colour.
TEST_F(SensorInputTest, ColourTellsApartTheSameShapeWhenTheCueIsOn) {
  Start({"--colour-weight", "1", "--colour-cue", "histogram"});
  const PointCloud bowl = KinectView("bowl.pcd");
  ASSERT_FALSE(bowl.empty());
  auto coloured = [&](std::optional<std::array<char, 3>> rgb, float shift) {
    std::vector<float> xyz = CloudToXyz(bowl);
    for (std::size_t i = 0; i < xyz.size(); i += 3) xyz[i] += shift;
    v1::PointCloud c = Xyz(xyz);
    if (rgb) {
      std::string bytes;
      for (std::size_t i = 0; i < bowl.size(); ++i) bytes.append(rgb->data(), 3);
      c.set_rgb(bytes);
    }
    return c;
  };
  const std::array<char, 3> red = {char(200), 30, 30}, blue = {30, 30, char(200)};
  ASSERT_TRUE(client_->Teach("red bowl", {coloured(red, 0), coloured(red, 0.05f)}).ok());
  const auto mixed = client_->Teach("blue bowl", {coloured(blue, 0), coloured(std::nullopt, 0)});
  ASSERT_TRUE(mixed.ok()) << mixed.status.error_message();
  EXPECT_EQ(mixed.response.view_ids_size(), 2);
  for (const auto& [rgb, category] : {std::pair{red, "red bowl"}, std::pair{blue, "blue bowl"}}) {
    const auto r = client_->Recognize(coloured(rgb, 0.02f));
    ASSERT_TRUE(r.ok()) << r.status.error_message();
    EXPECT_EQ(r.response.category(), category);
  }
  const auto shape_only = client_->Recognize(coloured(std::nullopt, 0.02f));
  ASSERT_TRUE(shape_only.ok()) << shape_only.status.error_message();
  EXPECT_TRUE(shape_only.response.known());
  const auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_THAT(info.response.encoder_fingerprint(), HasSubstr("+colour:hsv"));
}

// A colour weight whose cue values a float16 memory cannot hold (beyond 65504: they would be
// stored as infinity, every distance to them NaN, and a Recognize crashed the daemon): a coloured
// view is refused with a status that says what to change, nothing of it is stored, views without
// colour still work, and a float32 memory holds them. Restarted over that memory in float16, the
// daemon refuses to start and says why.
TEST_F(SensorInputTest, ColourCueValuesAFloat16MemoryCannotHoldAreRefusedAndNothingIsStored) {
  const std::vector<std::string> heavy = {"--colour-weight", "1000000", "--colour-cue",
                                          "histogram"};
  Start(heavy);
  const PointCloud bowl = KinectView("bowl.pcd");
  ASSERT_FALSE(bowl.empty());
  const v1::PointCloud plain = Xyz(CloudToXyz(bowl));
  v1::PointCloud red = plain;
  std::string bytes;
  for (std::size_t i = 0; i < bowl.size(); ++i) bytes.append({char(200), 30, 30});
  red.set_rgb(bytes);

  const auto refused = client_->Teach("bowl", {plain, red});
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(refused.status.error_message(), HasSubstr("float16"));
  EXPECT_THAT(refused.status.error_message(), HasSubstr("memory_precision float32"));
  const auto asked = client_->Recognize(red);
  EXPECT_EQ(asked.status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.views(), 0u) << "a refused Teach stored part of itself";

  ASSERT_TRUE(client_->Teach("bowl", {plain}).ok());
  const auto shape_only = client_->Recognize(plain);
  ASSERT_TRUE(shape_only.ok()) << shape_only.status.error_message();
  EXPECT_EQ(shape_only.response.category(), "bowl");

  // float32 holds the values; the same memory read back in float16 cannot.
  ASSERT_EQ(daemon_->Stop(), 0);
  std::vector<std::string> wide = heavy;
  wide.insert(wide.end(), {"--memory-precision", "float32"});
  Start(wide);
  ASSERT_TRUE(client_->Teach("red bowl", {red}).ok());
  const auto red_answer = client_->Recognize(red);
  ASSERT_TRUE(red_answer.ok()) << red_answer.status.error_message();
  ASSERT_EQ(red_answer.response.candidates_size(), 2);  // the plain bowl ties it, on shape alone
  EXPECT_EQ(red_answer.response.candidates(1).category(), "red bowl");
  EXPECT_EQ(red_answer.response.candidates(1).distance(), 0.0f);
  ASSERT_EQ(daemon_->Stop(), 0);
  daemon_->Start(heavy);
  EXPECT_NE(daemon_->WaitExit(), 0);
  EXPECT_THAT(daemon_->Log(), HasSubstr("memory_precision float32"));
}

// A cloud's own up (PointCloud.up, a robot's TF) on a daemon with frame_up: a ModelNet10 chair
// turned on its side and sent with the up it now has is framed as the upright chair is (same
// answer, same distance, its pose turned with it); taught that way it is stored turned back, so
// the upright chair sent without an up finds it at distance 0, and so does one taught by the
// view_id of a Recognize sent with an up. Without an up the turned chair is framed about the
// daemon's z and lands farther.
TEST_F(SensorInputTest, ACloudsOwnUpFramesItUprightLikeTheDaemonsUp) {
  Start({"--encoder", "cnn", "--cnn-model",
         testing::SharedPath("models/mobilenetv2-12-int8-dequant-f32.onnx"), "--frame-up",
         "0,0,1"});
  auto load = [](const std::string& rel) {
    StatusOr<PointCloud> c = LoadPcdFile(testing::ModelNetPath(rel));
    EXPECT_TRUE(c.ok()) << c.status().message();
    return c.ok() ? std::move(c).value() : PointCloud{};
  };
  for (const char* c : {"chair", "table"}) {
    std::vector<v1::PointCloud> views;
    for (int i = 1; i <= 3; ++i) {
      views.push_back(Xyz(
          CloudToXyz(load(std::string(c) + "/train/" + c + "_000" + std::to_string(i) + ".pcd"))));
    }
    ASSERT_TRUE(client_->Teach(c, views).ok());
  }
  // On its side: z goes to -y, and a turn about the new up.
  const Eigen::Matrix3d turn = (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  const Eigen::Vector3d up = turn * Eigen::Vector3d::UnitZ();
  auto turned = [&](const PointCloud& c, bool with_up) {
    v1::PointCloud msg = Xyz(CloudToXyz(testing::Transform(c, turn, Eigen::Vector3d::Zero(), 1)));
    if (with_up) {
      msg.mutable_up()->set_x(2 * up.x());  // any length
      msg.mutable_up()->set_y(2 * up.y());
      msg.mutable_up()->set_z(2 * up.z());
    }
    return msg;
  };
  const PointCloud chair = load("chair/test/chair_0890.pcd");
  const auto upright = client_->Recognize(Xyz(CloudToXyz(chair)));
  const auto with_up = client_->Recognize(turned(chair, true));
  const auto without = client_->Recognize(turned(chair, false));
  ASSERT_TRUE(upright.ok() && with_up.ok() && without.ok()) << with_up.status.error_message();
  EXPECT_EQ(with_up.response.category(), upright.response.category());
  EXPECT_NEAR(with_up.response.distance(), upright.response.distance(),
              0.02 * upright.response.distance() + 1e-3);
  EXPECT_GT(without.response.distance(), with_up.response.distance());
  const auto& p = upright.response.pose().position();
  const Eigen::Vector3d moved = turn * Eigen::Vector3d(p.x(), p.y(), p.z());
  const auto& q = with_up.response.pose().position();
  EXPECT_NEAR(q.x(), moved.x(), 1e-3);
  EXPECT_NEAR(q.y(), moved.y(), 1e-3);
  EXPECT_NEAR(q.z(), moved.z(), 1e-3);

  const PointCloud other = load("chair/train/chair_0004.pcd");
  ASSERT_TRUE(client_->Teach("chair", {turned(other, true)}).ok());
  const auto found = client_->Recognize(Xyz(CloudToXyz(other)));
  ASSERT_TRUE(found.ok());
  EXPECT_EQ(found.response.category(), "chair");
  EXPECT_NEAR(found.response.distance(), 0.0f, 1.0f);
  // A recent view sent with an up is kept turned too: taught by its view_id, it is framed as
  // when it was recognized.
  const PointCloud third = load("chair/train/chair_0005.pcd");
  const auto seen = client_->Recognize(turned(third, true));
  ASSERT_TRUE(seen.ok());
  ASSERT_TRUE(client_->TeachViews("chair", {seen.response.view_id()}).ok());
  const auto again = client_->Recognize(Xyz(CloudToXyz(third)));
  ASSERT_TRUE(again.ok());
  EXPECT_NEAR(again.response.distance(), 0.0f, 1.0f);
}

// A cloud's up on a daemon without frame_up, or an up that is no direction: INVALID_ARGUMENT,
// and nothing is stored.
TEST_F(SensorInputTest, AnUpTheDaemonCannotUseIsRefusedAndNothingIsStored) {
  Start();
  const PointCloud bowl = KinectView("bowl.pcd");
  v1::PointCloud with_up = Xyz(CloudToXyz(bowl));
  with_up.mutable_up()->set_z(1);
  const auto refused = client_->Teach("bowl", {with_up});
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(refused.status.error_message(), HasSubstr("--frame-up"));
  EXPECT_THAT(refused.status.error_message(), HasSubstr("nothing was stored"));
  EXPECT_EQ(client_->Recognize(with_up).status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  v1::PointCloud zero = Xyz(CloudToXyz(bowl));
  zero.mutable_up();  // present, all zero
  v1::PointCloud nan = Xyz(CloudToXyz(bowl));
  nan.mutable_up()->set_x(std::numeric_limits<double>::quiet_NaN());
  for (const v1::PointCloud& bad : {zero, nan}) {
    const auto r = client_->Recognize(bad);
    EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_THAT(r.status.error_message(), HasSubstr("up must be a direction"));
  }
  const auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.views(), 0u);
}

TEST_F(SensorInputTest, BadSensorInputGetsAnActionableStatusAndLosesNothing) {
  Start();
  const DepthFrame frame = Rasterize(KinectView("bowl.pcd"));
  ASSERT_TRUE(client_->Teach("bowl", {Depth16(frame)}).ok());

  v1::PointCloud short_data = Depth16(frame);
  short_data.mutable_depth()->mutable_data()->pop_back();
  v1::PointCloud rgb8 = Depth16(frame);
  rgb8.mutable_depth()->set_encoding("rgb8");
  v1::PointCloud no_fx = Depth16(frame);
  no_fx.mutable_depth()->set_fx(0);
  v1::PointCloud bad_mask = Depth16(frame);
  bad_mask.mutable_depth()->set_mask("\1\1\1");
  v1::PointCloud empty_mask = Depth16(frame);
  empty_mask.mutable_depth()->set_mask(std::string(kWidth * kHeight, '\0'));
  RosPointCloud2 no_z = OrganizedCloud(frame);
  no_z.fields.erase(no_z.fields.begin() + 2);
  RosPointCloud2 doubles = OrganizedCloud(frame);
  doubles.fields[0].datatype = 8;
  RosPointCloud2 short_rows = OrganizedCloud(frame);
  short_rows.row_step -= 32;
  RosPointCloud2 outside = OrganizedCloud(frame);
  outside.fields[3].offset = 30;
  v1::PointCloud both = Depth16(frame);
  both.add_xyz(1);
  both.add_xyz(2);
  both.add_xyz(3);

  struct Case {
    std::string name;
    v1::PointCloud cloud;
    std::string says;
  };
  const std::vector<Case> cases = {
      {"depth data one byte short", short_data, "need"},
      {"depth encoding rgb8", rgb8, "16UC1"},
      {"depth without fx", no_fx, "focal lengths"},
      {"mask of 3 bytes", bad_mask, "one byte per pixel"},
      {"mask that keeps nothing", empty_mask, "no points"},
      {"point_cloud2 without z", CloudFromRosPointCloud2(no_z), "no 'z' field"},
      {"point_cloud2 with FLOAT64 x", CloudFromRosPointCloud2(doubles), "FLOAT32"},
      {"point_cloud2 row_step too short", CloudFromRosPointCloud2(short_rows), "row_step"},
      {"point_cloud2 field beyond the point", CloudFromRosPointCloud2(outside), "point_step"},
      {"depth and xyz", both, "more than one of"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const auto r = client_->Recognize(c.cloud);
    EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_THAT(r.status.error_message(), HasSubstr(c.says));
    EXPECT_EQ(client_->Teach("bowl", {c.cloud}).status.error_code(),
              grpc::StatusCode::INVALID_ARGUMENT);
  }
  // Still serving, the memory as it was.
  const auto r = client_->Recognize(Depth16(frame));
  ASSERT_TRUE(r.ok()) << r.status.error_message();
  EXPECT_EQ(r.response.category(), "bowl");
  const auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.views(), 1u);
}

}  // namespace
}  // namespace orthonet
