// TrackStore's bounds: views per track, tracks, bytes and age; what an expired or unknown track
// answers; which track ids are accepted.
#include "app/track_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <thread>

namespace orthonet {
namespace {

using ::testing::HasSubstr;

TrackView ViewOf(std::size_t points) {
  auto v = std::make_shared<NewView>();
  v->xyz.assign(points * 3, 1.0f);
  v->descriptor.assign(16, 0.5f);
  return {std::move(v), {}, 0};
}

TEST(TrackStore, ATrackKeepsItsLatestViewsOnly) {
  TrackLimits limits;
  limits.views_per_track = 3;
  TrackStore store(limits);
  std::vector<std::shared_ptr<const NewView>> sent;
  for (int i = 0; i < 5; ++i) {
    TrackView v = ViewOf(10);
    sent.push_back(v.view);
    EXPECT_EQ(store.Add("t", std::move(v), nullptr).size(), std::min(i + 1, 3));
  }
  StatusOr<std::vector<TrackView>> held = store.Get("t");
  ASSERT_TRUE(held.ok());
  ASSERT_EQ(held->size(), 3u);
  EXPECT_EQ((*held)[0].view, sent[2]);
  EXPECT_EQ((*held)[2].view, sent[4]);
  EXPECT_EQ(store.Usage().views, 3u);
}

TEST(TrackStore, TheLeastRecentlySeenTrackGoesBeyondTheCountAndByteCaps) {
  TrackLimits limits;
  limits.max_tracks = 2;
  TrackStore store(limits);
  store.Add("a", ViewOf(10), nullptr);
  store.Add("b", ViewOf(10), nullptr);
  store.Add("a", ViewOf(10), nullptr);  // a was seen last
  store.Add("c", ViewOf(10), nullptr);
  EXPECT_TRUE(store.Get("a").ok());
  EXPECT_FALSE(store.Get("b").ok());
  EXPECT_TRUE(store.Get("c").ok());
  EXPECT_EQ(store.Usage().tracks, 2u);
  EXPECT_EQ(store.Usage().evicted, 1u);

  TrackLimits small;
  const std::size_t one = TrackStore::ViewBytes(ViewOf(1000));
  small.max_bytes = 3 * one;
  TrackStore bytes(small);
  for (int i = 0; i < 10; ++i) bytes.Add("t" + std::to_string(i), ViewOf(1000), nullptr);
  const TrackUsage u = bytes.Usage();
  EXPECT_LE(u.bytes, small.max_bytes);
  EXPECT_EQ(u.tracks, 3u);
  EXPECT_TRUE(bytes.Get("t9").ok());
  // A track alone above the cap keeps its latest view (the other tracks go).
  bytes.Add("big", ViewOf(10000), nullptr);
  bytes.Add("big", ViewOf(10000), nullptr);
  StatusOr<std::vector<TrackView>> big = bytes.Get("big");
  ASSERT_TRUE(big.ok());
  EXPECT_EQ(big->size(), 1u);
  EXPECT_EQ(bytes.Usage().tracks, 1u);
}

TEST(TrackStore, AnExpiredTrackIsNotFoundSayingSoAndRestartsWhenSeenAgain) {
  TrackLimits limits;
  limits.ttl = std::chrono::seconds(1);
  TrackStore store(limits);
  store.Add("t", ViewOf(10), nullptr);
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  StatusOr<std::vector<TrackView>> gone = store.Get("t");
  ASSERT_FALSE(gone.ok());
  EXPECT_EQ(gone.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(gone.status().message(), HasSubstr("expired"));
  EXPECT_THAT(gone.status().message(), HasSubstr("1 s"));
  EXPECT_EQ(store.Usage().expired, 1u);
  bool restarted = false;
  EXPECT_EQ(store.Add("t", ViewOf(10), &restarted).size(), 1u);
  EXPECT_TRUE(restarted);
  store.Add("t", ViewOf(10), &restarted);
  EXPECT_FALSE(restarted);
  StatusOr<std::vector<TrackView>> unknown = store.Get("never");
  ASSERT_FALSE(unknown.ok());
  EXPECT_THAT(unknown.status().message(), HasSubstr("unknown to this daemon"));
}

TEST(TrackStore, TrackIdsAreShortPrintableNames) {
  EXPECT_TRUE(ValidateTrackId("robot1/table:7_a-b.c").ok());
  EXPECT_FALSE(ValidateTrackId("").ok());
  EXPECT_FALSE(ValidateTrackId(std::string(129, 'a')).ok());
  const Status space = ValidateTrackId("a b");
  EXPECT_EQ(space.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(space.message(), HasSubstr("track_id"));
}

}  // namespace
}  // namespace orthonet
