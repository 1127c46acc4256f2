#include "rpc/stream_frames.h"

#include <chrono>

namespace orthonet {

void StreamFrames::Put(const std::string& stream, const v1::PointCloud& cloud,
                       const v1::RecognizeSceneResponse& scene) {
  const std::size_t bytes = cloud.ByteSizeLong() + scene.ByteSizeLong() + stream.size();
  if (bytes > max_bytes_) return;
  auto frame = std::make_shared<Frame>();
  frame->cloud = cloud;
  frame->scene = scene;
  frame->bytes = bytes;
  frame->received_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                           std::chrono::system_clock::now().time_since_epoch())
                           .count();
  std::lock_guard lock(mu_);
  auto it = frames_.find(stream);
  if (it != frames_.end()) {
    frame->number = it->second.frame->number + 1;
    bytes_ -= it->second.frame->bytes;
    order_.erase(it->second.at);
    frames_.erase(it);
  } else {
    frame->number = 1;
  }
  order_.push_front(stream);
  frames_[stream] = Entry{std::move(frame), order_.begin()};
  bytes_ += bytes;
  EvictLocked();
}

void StreamFrames::EvictLocked() {
  while (!order_.empty() && (frames_.size() > max_streams_ || bytes_ > max_bytes_)) {
    auto last = frames_.find(order_.back());
    bytes_ -= last->second.frame->bytes;
    frames_.erase(last);
    order_.pop_back();
  }
}

std::shared_ptr<const StreamFrames::Frame> StreamFrames::Get(const std::string& stream) const {
  std::lock_guard lock(mu_);
  auto it = frames_.find(stream);
  return it == frames_.end() ? nullptr : it->second.frame;
}

std::pair<std::size_t, std::size_t> StreamFrames::Usage() const {
  std::lock_guard lock(mu_);
  return {frames_.size(), bytes_};
}

std::vector<std::string> StreamFrames::Streams() const {
  std::lock_guard lock(mu_);
  return {order_.begin(), order_.end()};
}

}  // namespace orthonet
