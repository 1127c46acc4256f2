// StreamFrames: the last frame each camera stream sent to RecognizeScene, with the answer it got,
// for people who watch what a robot sees (GetStreamFrame; the teaching console follows a stream
// with it). In RAM only, as the streams themselves: at most `max_streams` streams and
// `max_bytes` of frames together, the least recently updated let go first; a frame larger than
// the whole budget is not kept. Thread-safe.
#pragma once

#include <cstdint>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "orthonet/v1/orthonet.pb.h"

namespace orthonet {

class StreamFrames {
 public:
  struct Frame {
    std::uint64_t number = 0;          // 1 for a stream's first frame kept, then one more per frame
    std::int64_t received_ms = 0;      // Unix time
    v1::PointCloud cloud;              // as the robot sent it
    v1::RecognizeSceneResponse scene;  // with every object's indices into the cloud
    std::size_t bytes = 0;
  };

  StreamFrames(std::size_t max_streams, std::size_t max_bytes)
      : max_streams_(max_streams), max_bytes_(max_bytes) {}

  // Keeps `cloud` and `scene` as `stream`'s last frame (a copy of each).
  void Put(const std::string& stream, const v1::PointCloud& cloud,
           const v1::RecognizeSceneResponse& scene);
  // The stream's last frame, or null if none is kept.
  std::shared_ptr<const Frame> Get(const std::string& stream) const;
  // The streams with a frame kept, most recently updated first.
  std::vector<std::string> Streams() const;
  bool enabled() const { return max_bytes_ > 0; }
  // What is kept now: streams and bytes; and the bound.
  std::pair<std::size_t, std::size_t> Usage() const;
  std::size_t max_bytes() const { return max_bytes_; }

 private:
  void EvictLocked();

  const std::size_t max_streams_, max_bytes_;
  mutable std::mutex mu_;
  std::list<std::string> order_;  // most recent first
  struct Entry {
    std::shared_ptr<const Frame> frame;
    std::list<std::string>::iterator at;
  };
  std::map<std::string, Entry> frames_;
  std::size_t bytes_ = 0;
};

}  // namespace orthonet
