// StoredFrames: the frames a taught view is stored under. The sign step of the reference frame
// (Pearson correlation of the XoZ and YoZ projections, paper section III-A) is close to a coin
// toss for objects whose projections are nearly symmetric, and two objects of one category often
// end up in frames that differ by a sign: then their projections are mirrored and a CNN finds them
// far apart. Storing each taught view under all four sign choices of its principal axes lets a
// query match in whichever frame its own sign step picked (measured on ModelNet10 with
// MobileNet-v2: docs/results/modelnet10.md). A query is still encoded once, in its own frame;
// a stored view costs four encodings and four descriptors.
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "orthonet/core/encoders/descriptor.h"
#include "orthonet/core/geometry/prepared_object.h"
#include "orthonet/core/status.h"

namespace orthonet {

class Encoder;

enum class StoredFrames {
  kObject,    // the object's own frame only (the paper's memory)
  kAllSigns,  // its frame and the three others with X and/or Y negated (Z = X x Y); upright:
              // its frame and its three quarter turns about up
};

const char* StoredFramesName(StoredFrames frames);  // "object", "all-signs"
std::optional<StoredFrames> ParseStoredFrames(std::string_view name);
// Descriptors per stored view: 1 or 4.
std::size_t FrameCount(StoredFrames frames);

// The fingerprint stored with every view of a memory: the encoder's, plus the frames when a view
// holds more than one, the cleanup's smoothing when it is on (it moves every point) and whether
// frames are upright, so that a daemon never compares descriptors made another way.
std::string MemoryFingerprint(std::string_view encoder_fingerprint, StoredFrames frames,
                              const CleanupOptions& cleanup, const FrameOptions& frame);

// The object in each frame it is stored under: its own frame first, then X, Y, and both negated;
// for an upright frame, its own and the three quarter turns about up.
std::vector<PreparedObject> FramesToStore(const PreparedObject& object, StoredFrames frames);

// What encodes a batch of objects (an Encoder's EncodeBatch, or a queue in front of it).
using EncodeObjects =
    std::function<StatusOr<std::vector<Descriptor>>(std::span<const PreparedObject* const>)>;

// The descriptors to store for `objects`: per object, its FrameCount(frames) descriptors one after
// the other (FramesToStore order), all encoded in one call of `encode` (none when nothing is left
// to encode). `own`, empty or one per object, may hold a descriptor already encoded in an object's
// own frame (a Recognize's recent view has one; nullptr where none, as for a cloud sent along): it
// is stored as it is, and only the other frames are encoded.
StatusOr<std::vector<Descriptor>> EncodeForMemory(std::span<const PreparedObject* const> objects,
                                                  StoredFrames frames, const EncodeObjects& encode,
                                                  std::span<const Descriptor* const> own = {});
// The same through `encoder`'s EncodeBatch.
StatusOr<std::vector<Descriptor>> EncodeForMemory(std::span<const PreparedObject* const> objects,
                                                  StoredFrames frames, const Encoder& encoder,
                                                  std::span<const Descriptor* const> own = {});

}  // namespace orthonet
