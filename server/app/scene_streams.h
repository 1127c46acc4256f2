// SceneStreams: the objects each camera stream is following (RecognizeSceneRequest.stream_id).
// A frame's objects are matched to the stream's by their boxes in the fixed frame the request's
// world_from_camera names (AssociateBoxes); a matched object keeps its track_id, an object not
// seen for more than `max_missed` frames is let go (an occlusion of a few frames is survived),
// and an object new to the stream gets a new id "<stream_id>/<n>". In RAM, bounded in streams
// (the least recently seen goes) and in age like the tracks. Thread safe; frames of one stream
// are associated one at a time.
#pragma once

#include <chrono>
#include <cstdint>
#include <list>
#include <mutex>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "orthonet/core/scenes/box_association.h"

namespace orthonet {

struct StreamLimits {
  std::size_t max_streams = 64;
  std::size_t max_missed = 5;  // frames an object may go unseen and keep its id
  float gate = 0.5f;           // AssociateBoxes
  std::chrono::seconds ttl{60};
};

class SceneStreams {
 public:
  using Clock = std::chrono::steady_clock;
  explicit SceneStreams(StreamLimits limits) : limits_(limits) {}

  // The track_id of each of the frame's objects, in order.
  std::vector<std::string> Associate(const std::string& stream_id,
                                     std::span<const WorldBox> objects);
  std::size_t streams();
  const StreamLimits& limits() const { return limits_; }

 private:
  struct Followed {
    std::string track_id;
    WorldBox box;
    std::size_t missed = 0;
  };
  struct Stream {
    std::string id;
    std::vector<Followed> objects;
    std::uint64_t next = 1;
    Clock::time_point seen;
  };
  StreamLimits limits_;
  std::mutex mu_;
  std::list<Stream> lru_;  // most recently seen first
  std::unordered_map<std::string, std::list<Stream>::iterator> index_;
};

}  // namespace orthonet
