// SceneStreams: an object keeps its track_id across frames while it moves within the gate,
// survives a few frames unseen, is let go after more, and a new object gets a new id; streams
// are separate and bounded.
#include "app/scene_streams.h"

#include <gtest/gtest.h>

namespace orthonet {
namespace {

WorldBox At(float x) { return {Eigen::Vector3f(x, 0, 0), 0.2f}; }

TEST(SceneStreams, ObjectsKeepTheirIdsSurviveOcclusionAndNewOnesGetNewIds) {
  StreamLimits limits;
  limits.max_missed = 2;
  SceneStreams streams(limits);
  const std::vector<std::string> first = streams.Associate("cam", std::vector{At(0), At(1)});
  EXPECT_EQ(first, (std::vector<std::string>{"cam/1", "cam/2"}));
  // Moved a little, listed in the other order.
  EXPECT_EQ(streams.Associate("cam", std::vector{At(1.02f), At(0.01f)}),
            (std::vector<std::string>{"cam/2", "cam/1"}));
  // cam/2 hidden for two frames, then back: same id. A third object appears.
  EXPECT_EQ(streams.Associate("cam", std::vector{At(0)}), std::vector<std::string>{"cam/1"});
  EXPECT_EQ(streams.Associate("cam", std::vector{At(0)}), std::vector<std::string>{"cam/1"});
  EXPECT_EQ(streams.Associate("cam", std::vector{At(0), At(1), At(3)}),
            (std::vector<std::string>{"cam/1", "cam/2", "cam/3"}));
  // Gone for three frames (more than max_missed): back with a new id.
  for (int i = 0; i < 3; ++i) streams.Associate("cam", std::vector{At(0), At(1)});
  EXPECT_EQ(streams.Associate("cam", std::vector{At(0), At(1), At(3)})[2], "cam/4");
  // Another stream has its own objects and ids.
  EXPECT_EQ(streams.Associate("other", std::vector{At(0)}), std::vector<std::string>{"other/1"});
  EXPECT_EQ(streams.streams(), 2u);
}

TEST(SceneStreams, TheLeastRecentlySeenStreamGoesBeyondTheCap) {
  StreamLimits limits;
  limits.max_streams = 2;
  SceneStreams streams(limits);
  streams.Associate("a", std::vector{At(0)});
  streams.Associate("b", std::vector{At(0)});
  streams.Associate("c", std::vector{At(0)});
  EXPECT_EQ(streams.streams(), 2u);
  // "a" was let go: its object starts again at 1.
  EXPECT_EQ(streams.Associate("a", std::vector{At(0)}), std::vector<std::string>{"a/1"});
  EXPECT_EQ(streams.Associate("c", std::vector{At(0)}), std::vector<std::string>{"c/1"});
}

}  // namespace
}  // namespace orthonet
