// StreamFrames: each stream's last frame, numbered, within its two bounds (streams and bytes),
// the least recently updated let go first; a frame larger than the budget is not kept.
#include "rpc/stream_frames.h"

#include <gtest/gtest.h>

namespace orthonet {
namespace {

v1::PointCloud Cloud(std::size_t bytes) {
  v1::PointCloud c;
  c.set_pcd(std::string(bytes, 'x'));
  return c;
}

v1::RecognizeSceneResponse Scene(std::uint64_t points) {
  v1::RecognizeSceneResponse s;
  s.set_scene_points(points);
  return s;
}

TEST(StreamFrames, KeepsEachStreamsLastFrameNumbered) {
  StreamFrames frames(4, 1 << 20);
  EXPECT_EQ(frames.Get("cam"), nullptr);
  frames.Put("cam", Cloud(100), Scene(1));
  frames.Put("cam", Cloud(100), Scene(2));
  frames.Put("other", Cloud(100), Scene(3));
  auto cam = frames.Get("cam");
  ASSERT_NE(cam, nullptr);
  EXPECT_EQ(cam->number, 2u);
  EXPECT_EQ(cam->scene.scene_points(), 2u);
  EXPECT_EQ(cam->cloud.pcd().size(), 100u);
  EXPECT_GT(cam->received_ms, 0);
  EXPECT_EQ(frames.Get("other")->number, 1u);
  EXPECT_EQ(frames.Streams(), (std::vector<std::string>{"other", "cam"}));
  EXPECT_EQ(frames.Usage().first, 2u);
}

TEST(StreamFrames, LetsTheLeastRecentlyUpdatedGoAtEitherBound) {
  StreamFrames by_count(2, 1 << 20);
  for (const char* s : {"a", "b", "c"}) by_count.Put(s, Cloud(10), Scene(1));
  EXPECT_EQ(by_count.Get("a"), nullptr);
  EXPECT_NE(by_count.Get("c"), nullptr);

  StreamFrames by_bytes(10, 3000);
  by_bytes.Put("a", Cloud(1000), Scene(1));
  by_bytes.Put("b", Cloud(1000), Scene(1));
  by_bytes.Put("a", Cloud(1000), Scene(1));  // a is the most recent now
  by_bytes.Put("c", Cloud(1000), Scene(1));
  EXPECT_EQ(by_bytes.Get("b"), nullptr);
  EXPECT_NE(by_bytes.Get("a"), nullptr);
  EXPECT_NE(by_bytes.Get("c"), nullptr);
  EXPECT_LE(by_bytes.Usage().second, 3000u);

  // Larger than the whole budget: not kept, and the stream's earlier frame stays.
  by_bytes.Put("c", Cloud(5000), Scene(9));
  EXPECT_EQ(by_bytes.Get("c")->scene.scene_points(), 1u);

  StreamFrames none(10, 0);
  EXPECT_FALSE(none.enabled());
  none.Put("a", Cloud(1), Scene(1));
  EXPECT_EQ(none.Get("a"), nullptr);
}

}  // namespace
}  // namespace orthonet
