// Stored frames: a taught view kept under all four sign choices of its axes, so that a query
// whose sign step went the other way still finds it (on the real MobileNet-v2).
#include <gtest/gtest.h>

#include "orthonet/core/encoders/cnn_encoder.h"
#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/geometry/stored_frames.h"
#include "orthonet/core/memory/distance.h"
#include "orthonet/core/memory/instance_memory.h"
#include "shared_data.h"

namespace orthonet {
namespace {

PreparedObject Prepare(const std::string& rel) {
  StatusOr<PointCloud> c = LoadPcdFile(testing::ModelNetPath(rel));
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  StatusOr<PreparedObject> o = PrepareObject(std::move(c).value(), ValidationLimits{});
  EXPECT_TRUE(o.ok()) << o.status().ToString();
  return std::move(o).value();
}

TEST(StoredFrames, NamesCountsAndFingerprints) {
  EXPECT_EQ(ParseStoredFrames("object"), StoredFrames::kObject);
  EXPECT_EQ(ParseStoredFrames("all-signs"), StoredFrames::kAllSigns);
  EXPECT_FALSE(ParseStoredFrames("all"));
  EXPECT_STREQ(StoredFramesName(StoredFrames::kAllSigns), "all-signs");
  EXPECT_EQ(FrameCount(StoredFrames::kObject), 1u);
  EXPECT_EQ(FrameCount(StoredFrames::kAllSigns), 4u);
  // The paper's layout keeps the encoder's own fingerprint (memories from before stay valid).
  const CleanupOptions none;
  EXPECT_EQ(MemoryFingerprint("cnn/v1/x", StoredFrames::kObject, none, FrameOptions{}), "cnn/v1/x");
  EXPECT_EQ(MemoryFingerprint("cnn/v1/x", StoredFrames::kAllSigns, none, FrameOptions{}),
            "cnn/v1/x/frames=all-signs");
  // Smoothing moves every point, so its setting is part of what a descriptor was made with; the
  // other cleanup steps leave a clean object's points as they are.
  CleanupOptions smooth = none;
  smooth.smoothing_radius = 2.5;
  smooth.cluster_tolerance = 2;
  EXPECT_EQ(MemoryFingerprint("cnn/v1/x", StoredFrames::kAllSigns, smooth, FrameOptions{}),
            "cnn/v1/x/frames=all-signs/smooth=2.5");
  EXPECT_EQ(MemoryFingerprint("g", StoredFrames::kObject, SensorCleanupDefaults(), FrameOptions{}),
            "g");
}

TEST(StoredFrames, TheObjectsOwnFrameFirstThenXYAndBothNegated) {
  const PreparedObject object = Prepare("chair/test/chair_0890.pcd");
  const std::vector<PreparedObject> frames = FramesToStore(object, StoredFrames::kAllSigns);
  ASSERT_EQ(frames.size(), 4u);
  ASSERT_EQ(FramesToStore(object, StoredFrames::kObject).size(), 1u);
  const Eigen::Vector3d signs[] = {{1, 1, 1}, {-1, 1, -1}, {1, -1, -1}, {-1, -1, 1}};
  for (std::size_t f = 0; f < 4; ++f) {
    const Eigen::Matrix3d& axes = frames[f].frame.axes;
    EXPECT_NEAR(axes.determinant(), 1.0, 1e-9) << "frame " << f;  // still right-handed
    for (int a = 0; a < 3; ++a) {
      EXPECT_TRUE(axes.col(a).isApprox(signs[f](a) * object.frame.axes.col(a), 1e-12))
          << "frame " << f << " axis " << a;
    }
    // The same points, seen from the flipped axes.
    ASSERT_EQ(frames[f].local.size(), object.local.size());
    EXPECT_TRUE(frames[f].local[7].isApprox(signs[f].cast<float>().cwiseProduct(object.local[7])));
  }
}

// Tells objects apart in a stand-in descriptor: the x of the first point (a frame changes the
// object-frame points, not the cloud).
float Marker(const PreparedObject& o) { return o.cloud.points.front().x(); }

// A stand-in encoder: per object, the signs of its frame's X and Y axes against `reference`'s,
// then its Marker. Each call's batch size is appended to `batches`.
EncodeObjects SignsAndMarker(const PreparedObject& reference, std::vector<std::size_t>& batches) {
  return [&reference, &batches](std::span<const PreparedObject* const> batch) {
    batches.push_back(batch.size());
    std::vector<Descriptor> out;
    for (const PreparedObject* o : batch) {
      out.push_back({static_cast<float>(o->frame.axes.col(0).dot(reference.frame.axes.col(0)) > 0),
                     static_cast<float>(o->frame.axes.col(1).dot(reference.frame.axes.col(1)) > 0),
                     Marker(*o)});
    }
    return StatusOr<std::vector<Descriptor>>(std::move(out));
  };
}

TEST(StoredFrames, EncodesEveryFrameInOneCallAndConcatenatesThemInOrder) {
  const PreparedObject a = Prepare("chair/test/chair_0890.pcd");
  const PreparedObject b = Prepare("bed/test/bed_0516.pcd");
  const PreparedObject* objects[] = {&a, &b};
  std::vector<std::size_t> batches;
  const EncodeObjects encode = SignsAndMarker(a, batches);
  StatusOr<std::vector<Descriptor>> d = EncodeForMemory(objects, StoredFrames::kAllSigns, encode);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  EXPECT_EQ(batches, std::vector<std::size_t>{8});
  ASSERT_EQ(d->size(), 2u);
  const float n = Marker(a);
  ASSERT_NE(n, Marker(b));
  EXPECT_EQ((*d)[0], (Descriptor{1, 1, n, 0, 1, n, 1, 0, n, 0, 0, n}));
  EXPECT_EQ((*d)[1].size(), 12u);
  EXPECT_EQ((*d)[1][2], Marker(b));
  // One frame: the encoder's own answer.
  d = EncodeForMemory(objects, StoredFrames::kObject, encode);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ((*d)[0], (Descriptor{1, 1, n}));
  // The encoder's errors come back as they are; a short answer is an error, not a crash.
  const EncodeObjects failing = [](std::span<const PreparedObject* const>) {
    return StatusOr<std::vector<Descriptor>>(ResourceExhausted("busy"));
  };
  EXPECT_EQ(EncodeForMemory(objects, StoredFrames::kAllSigns, failing).status().code(),
            StatusCode::kResourceExhausted);
  const EncodeObjects short_answer = [](std::span<const PreparedObject* const>) {
    return StatusOr<std::vector<Descriptor>>(std::vector<Descriptor>(1, Descriptor{1}));
  };
  EXPECT_EQ(EncodeForMemory(objects, StoredFrames::kAllSigns, short_answer).status().code(),
            StatusCode::kInternal);
}

// A descriptor already encoded in an object's own frame (a Recognize's recent view) is stored as
// it is: only the other frames reach the encoder.
TEST(StoredFrames, AKnownOwnFrameDescriptorIsKeptAndOnlyTheOtherFramesAreEncoded) {
  const PreparedObject a = Prepare("chair/test/chair_0890.pcd");
  const PreparedObject b = Prepare("bed/test/bed_0516.pcd");
  const PreparedObject* objects[] = {&a, &b};
  std::vector<std::size_t> batches;
  const EncodeObjects encode = SignsAndMarker(a, batches);
  const Descriptor cached = {7, 7, 7};
  const Descriptor* own[] = {&cached, nullptr};
  StatusOr<std::vector<Descriptor>> d =
      EncodeForMemory(objects, StoredFrames::kAllSigns, encode, own);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  EXPECT_EQ(batches, std::vector<std::size_t>{7}) << "3 frames of a, 4 of b, in one call";
  const float n = Marker(a), m = Marker(b);
  ASSERT_NE(n, m);
  EXPECT_EQ((*d)[0], (Descriptor{7, 7, 7, 0, 1, n, 1, 0, n, 0, 0, n}));
  ASSERT_EQ((*d)[1].size(), 12u);
  EXPECT_EQ((*d)[1][2], m);
  EXPECT_EQ((*d)[1][11], m);
  // The known descriptor on the second object.
  batches.clear();
  const Descriptor* second[] = {nullptr, &cached};
  d = EncodeForMemory(objects, StoredFrames::kAllSigns, encode, second);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(batches, std::vector<std::size_t>{7});
  EXPECT_EQ((*d)[0], (Descriptor{1, 1, n, 0, 1, n, 1, 0, n, 0, 0, n}));
  ASSERT_EQ((*d)[1].size(), 12u);
  EXPECT_EQ(Descriptor((*d)[1].begin(), (*d)[1].begin() + 3), cached);
  EXPECT_EQ((*d)[1][5], m);
  // One frame: only the object without a descriptor is encoded.
  batches.clear();
  d = EncodeForMemory(objects, StoredFrames::kObject, encode, second);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(batches, std::vector<std::size_t>{1});
  EXPECT_EQ((*d)[0], (Descriptor{1, 1, n}));
  EXPECT_EQ((*d)[1], cached);
  // One frame, every descriptor known: nothing to encode, and the encoder is not called.
  batches.clear();
  const Descriptor* both[] = {&cached, &cached};
  d = EncodeForMemory(objects, StoredFrames::kObject, encode, both);
  ASSERT_TRUE(d.ok());
  EXPECT_TRUE(batches.empty());
  EXPECT_EQ((*d)[1], cached);
  const Descriptor* one[] = {&cached};  // one per object, or none
  EXPECT_EQ(EncodeForMemory(objects, StoredFrames::kAllSigns, encode, one).status().code(),
            StatusCode::kInternal);
}

// The CNN sees a sign flip as a mirrored image: far for the paper's memory, exact for all-signs.
// ("RealCnn" in the name keeps it out of CI's valgrind run, where its 7 forwards take 7 minutes.)
TEST(StoredFrames, OnTheRealCnnAFlippedQueryMatchesItsViewOnlyWhenAllSignsAreStored) {
  CnnOptions options;
  options.model_path = testing::SharedPath("models/mobilenetv2-12-int8-dequant-f32.onnx");
  StatusOr<std::unique_ptr<CnnEncoder>> cnn = CnnEncoder::Load(options);
  ASSERT_TRUE(cnn.ok()) << cnn.status().ToString();
  EXPECT_EQ((*cnn)->default_stored_frames(), StoredFrames::kAllSigns);
  const Encoder& encoder = **cnn;
  const PreparedObject taught = Prepare("chair/test/chair_0890.pcd");
  const PreparedObject other = Prepare("chair/test/chair_0891.pcd");
  const PreparedObject* views[] = {&taught, &other};
  InstanceMemory object(encoder.dimension(), DistanceKind::kChiSquared);
  InstanceMemory all(encoder.dimension(), DistanceKind::kChiSquared, {}, 4);
  StatusOr<std::vector<Descriptor>> one = EncodeForMemory(views, StoredFrames::kObject, encoder);
  StatusOr<std::vector<Descriptor>> four = EncodeForMemory(views, StoredFrames::kAllSigns, encoder);
  ASSERT_TRUE(one.ok() && four.ok());
  for (std::uint64_t v = 0; v < 2; ++v) {
    object.Add(v + 1, "chair", (*one)[v]);
    all.Add(v + 1, "chair", (*four)[v]);
  }
  for (const auto& [x, y] : {std::pair{true, false}, {false, true}, {true, true}}) {
    StatusOr<Descriptor> q = encoder.Encode(WithFlippedAxes(taught, x, y));
    ASSERT_TRUE(q.ok());
    const Neighbour paper = object.Nearest(*q, 1).at(0);
    const Neighbour stored = all.Nearest(*q, 1).at(0);
    std::cout << "flip x " << x << " y " << y << ": nearest view " << paper.distance
              << " (object frame only), " << stored.distance << " (all signs)\n";
    EXPECT_EQ(stored.view_id, 1u);
    EXPECT_FLOAT_EQ(stored.distance, 0);
    // Measured on this chair: 258, 244 and 86 (the default unknown_distance for concat is 620).
    EXPECT_GT(paper.distance, 50.0f);
  }
  // Unflipped, both memories answer the same.
  StatusOr<Descriptor> q = encoder.Encode(taught);
  ASSERT_TRUE(q.ok());
  EXPECT_FLOAT_EQ(object.Nearest(*q, 1).at(0).distance, 0);
  EXPECT_FLOAT_EQ(all.Nearest(*q, 1).at(0).distance, 0);
}

}  // namespace
}  // namespace orthonet
