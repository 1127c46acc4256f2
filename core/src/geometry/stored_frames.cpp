#include "orthonet/core/geometry/stored_frames.h"

#include <algorithm>
#include <sstream>

#include "orthonet/core/encoders/encoder.h"

namespace orthonet {

const char* StoredFramesName(StoredFrames frames) {
  return frames == StoredFrames::kAllSigns ? "all-signs" : "object";
}

std::optional<StoredFrames> ParseStoredFrames(std::string_view name) {
  if (name == "object") return StoredFrames::kObject;
  if (name == "all-signs") return StoredFrames::kAllSigns;
  return std::nullopt;
}

std::size_t FrameCount(StoredFrames frames) { return frames == StoredFrames::kAllSigns ? 4 : 1; }

std::string MemoryFingerprint(std::string_view encoder_fingerprint, StoredFrames frames,
                              const CleanupOptions& cleanup, const FrameOptions& frame) {
  std::string out(encoder_fingerprint);
  // The paper's layout keeps the bare encoder fingerprint, so memories written before stored
  // frames, smoothing and upright frames existed stay valid under those settings.
  if (frames != StoredFrames::kObject) out += std::string("/frames=") + StoredFramesName(frames);
  // Not the direction itself: clouds sent in another convention with its own up give the same
  // upright frames.
  if (frame.up) out += "/upright";
  if (cleanup.smoothing_radius > 0) {
    std::ostringstream radius;
    radius << cleanup.smoothing_radius;
    out += "/smooth=" + radius.str();
  }
  return out;
}

std::vector<PreparedObject> FramesToStore(const PreparedObject& object, StoredFrames frames) {
  std::vector<PreparedObject> out;
  out.push_back(object);
  if (frames == StoredFrames::kAllSigns && object.frame.upright) {
    // An upright frame cannot be upside down: its other choices are turns about up.
    for (int q = 1; q < 4; ++q) out.push_back(WithQuarterTurns(object, q));
  } else if (frames == StoredFrames::kAllSigns) {
    out.push_back(WithFlippedAxes(object, true, false));
    out.push_back(WithFlippedAxes(object, false, true));
    out.push_back(WithFlippedAxes(object, true, true));
  }
  return out;
}

StatusOr<std::vector<Descriptor>> EncodeForMemory(std::span<const PreparedObject* const> objects,
                                                  StoredFrames frames, const EncodeObjects& encode,
                                                  std::span<const Descriptor* const> own) {
  if (!own.empty() && own.size() != objects.size()) {
    return Internal("EncodeForMemory: " + std::to_string(own.size()) +
                    " own-frame descriptors for " + std::to_string(objects.size()) + " objects");
  }
  auto known = [&](std::size_t i) { return own.empty() ? nullptr : own[i]; };
  const bool any_known = std::any_of(own.begin(), own.end(), [](const Descriptor* d) { return d; });
  if (frames == StoredFrames::kObject && !any_known) return encode(objects);
  const std::size_t per = FrameCount(frames);
  // Every frame of every object that has no descriptor yet, in the order they are stored.
  std::vector<PreparedObject> variants;
  variants.reserve(objects.size() * per);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    std::vector<PreparedObject> all = FramesToStore(*objects[i], frames);
    for (std::size_t f = known(i) ? 1 : 0; f < all.size(); ++f)
      variants.push_back(std::move(all[f]));
  }
  std::vector<const PreparedObject*> batch;
  batch.reserve(variants.size());
  for (const PreparedObject& v : variants) batch.push_back(&v);
  std::vector<Descriptor> encoded;
  if (!batch.empty()) {
    StatusOr<std::vector<Descriptor>> e = encode(batch);
    if (!e.ok()) return e.status();
    encoded = std::move(e).value();
  }
  if (encoded.size() != batch.size()) {
    return Internal("the encoder returned " + std::to_string(encoded.size()) + " descriptors for " +
                    std::to_string(batch.size()) + " frames");
  }
  std::vector<Descriptor> out(objects.size());
  std::size_t next = 0;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    for (std::size_t f = 0; f < per; ++f) {
      const Descriptor& d = f == 0 && known(i) ? *known(i) : encoded[next++];
      out[i].insert(out[i].end(), d.begin(), d.end());
    }
  }
  return out;
}

StatusOr<std::vector<Descriptor>> EncodeForMemory(std::span<const PreparedObject* const> objects,
                                                  StoredFrames frames, const Encoder& encoder,
                                                  std::span<const Descriptor* const> own) {
  return EncodeForMemory(
      objects, frames,
      [&](std::span<const PreparedObject* const> all) { return encoder.EncodeBatch(all); }, own);
}

}  // namespace orthonet
