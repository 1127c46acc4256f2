// RecognitionPipeline: Recognize, Teach and Correct on core types. It validates what it is given,
// frames and encodes the objects (through the CNN's queue when there is one, within the caller's
// deadline), then classifies them against the learned memory or stores them in it. This is what
// the orthonet.v1 service does beyond translating messages, so it is tested in process
// (tests/server/recognition_test.cpp) with a real encoder and a real store.
#pragma once

#include <Eigen/Geometry>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>

#include "app/learned_memory.h"
#include "app/recent_views.h"
#include "app/scene_streams.h"
#include "app/server_config.h"
#include "app/track_store.h"
#include "orthonet/core/encoders/batching_encoder.h"
#include "orthonet/core/encoders/encoder.h"
#include "orthonet/core/geometry/prepared_object.h"
#include "orthonet/core/scenes/scene_segmentation.h"

namespace orthonet {

// A cloud still to be decoded: a request's clouds are decoded (a PCD file, say) only once the
// encoder's queue has room for them, so that an overloaded daemon refuses before the work.
using CloudSource = std::function<StatusOr<PointCloud>()>;

// Who asks, and until when.
struct Caller {
  // Work the caller will not wait for is dropped from the encoder's queue.
  Encoder::Deadline deadline = Encoder::Deadline::max();
  // Stored with every view this call writes.
  std::string client;
  // True once the caller has gone (cancelled the call): nothing is written then.
  std::function<bool()> cancelled = [] { return false; };
};

// A track's answer: all the views its track_id named so far (at most track_views, the latest),
// answering together (FuseTrack).
struct TrackAnswer {
  std::string track_id;
  Classification classification;
  std::size_t views = 0;   // fused
  bool restarted = false;  // the id was held before but had expired: this is a new track
};

struct ObjectAnswer {
  Classification classification;
  ReferenceFrame frame;  // the object's pose and box, in the cloud's frame
  std::string frame_id;
  std::size_t points = 0;       // as received
  std::size_t points_used = 0;  // after cleanup: what the frame and descriptor were made of
  // Names this view for a following Correct (kept config.recent_views_ttl_seconds).
  std::string view_id;
  // The classifier head chose classification.category (its softmax probability is also the
  // confidence); false: the memory did.
  bool head_decided = false;
  float head_probability = 0;
  // The memory version it was classified on.
  std::uint64_t memory_version = 0;
  // With a track_id: the track's answer, this view included.
  std::optional<TrackAnswer> track;
};

// A RecognizeScene of a camera stream: its objects are followed from frame to frame
// (SceneStreams), each with its track (TrackStore) answering from all the frames it was seen in.
struct SceneTracking {
  std::string stream_id;
  // Maps the camera's (the cloud's) coordinates into a fixed frame (TF's world or odom); the
  // identity for a still camera.
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
};

// RecognizeScene's answer: the segmentation (its objects' clouds dropped) and, per object kept,
// what Recognize gives with the object's indices into the scene.
struct SceneAnswer {
  SceneSegmentation segmentation;
  struct Object {
    ObjectAnswer recognized;
    std::vector<std::uint32_t> indices;
  };
  std::vector<Object> objects;  // largest first
  std::size_t scene_points = 0;
  std::size_t refused = 0;           // segments the object checks refused (a line of points, say)
  std::uint64_t memory_version = 0;  // every object was classified on this version or a later one
  // Milliseconds: decoding the scene, then per object cleanup and frame, the batch's encoding and
  // the classification (the segmentation's own stages are in segmentation.timings).
  double decode_ms = 0, prepare_ms = 0, encode_ms = 0, classify_ms = 0;
};

class RecognitionPipeline {
 public:
  // `queue` is `encoder` when the encoder batches across requests (the CNN), else null.
  RecognitionPipeline(const ServerConfig& config, const Encoder& encoder,
                      const BatchingEncoder* queue);

  // Top `top_k` candidates (0: 3). RESOURCE_EXHAUSTED when the encoder's queue is full;
  // FAILED_PRECONDITION with classifier = head and no usable head. With a track_id the view is
  // added to that track (created if new) and the track's answer is given too.
  StatusOr<ObjectAnswer> Recognize(const LearnedMemory& memory, const CloudSource& cloud,
                                   std::size_t top_k, const Caller& caller,
                                   const std::string& track_id = {});
  // Segments the scene (SegmentScene with `options`) and recognizes every object as Recognize
  // does, all objects encoded in one batch; each gets a view_id. With `tracking`, each object
  // is matched to the stream's followed objects and answered with its track too.
  StatusOr<SceneAnswer> RecognizeScene(const LearnedMemory& memory, const CloudSource& scene,
                                       const SceneOptions& options, std::size_t top_k,
                                       const Caller& caller,
                                       const SceneTracking* tracking = nullptr);
  // Stores every view under `category` (all checked before any is encoded, all encoded in one
  // batch), or none. A request_id seen before stores nothing and answers as the first time.
  // view_ids: views of recent Recognize / RecognizeScene answers, taught after `views`.
  // camera_views > 0: each view is also stored as what a camera sees of it from that many
  // viewpoints above it (VisiblePart at HemisphereViewpoints; views of fewer than min_points
  // points are left out), for teaching complete models to recognize single camera views.
  // track_id: the track's key views (at most track_key_views, SelectKeyViews) are taught after
  // the others; NOT_FOUND when the track is unknown or expired.
  // object: the name of the one object all these views show (NewView::object); '' = each view
  // its own, except a track's key views (one object of their own) and a view with its camera
  // views (one object).
  StatusOr<InsertResult> Teach(LearnedMemory& memory, const std::string& category,
                               std::span<const CloudSource> views, const std::string& request_id,
                               const Caller& caller, std::size_t camera_views = 0,
                               std::span<const std::string> view_ids = {},
                               const std::string& track_id = {}, const std::string& object = {});
  static constexpr std::size_t kMaxCameraViews = 16;
  // Stores the view of a recent Recognize (`view_id`) or `cloud` under `category`: the view when
  // it is still kept, else the cloud; at least one must be given. Or, with `track_id` (and
  // neither of them), the track's key views as Teach stores them.
  StatusOr<InsertResult> Correct(LearnedMemory& memory, const std::string& category,
                                 const std::string& view_id, const CloudSource* cloud,
                                 const std::string& request_id, const Caller& caller,
                                 const std::string& track_id = {});

  // The neighbour rule and unknown distance in force (config, "auto" resolved by the encoder).
  const NeighbourRule& rule() const { return rule_; }
  float unknown_distance() const { return unknown_distance_; }
  const BatchingEncoder* queue() const { return queue_; }
  // What the tracks hold now (GetMemoryInfo).
  TrackUsage track_usage() const { return tracks_.Usage(); }
  const TrackLimits& track_limits() const { return tracks_.limits(); }

 private:
  // FAILED_PRECONDITION when config classifier = head and the memory has no usable head.
  Status CheckHead(const LearnedMemory& memory) const;
  // RESOURCE_EXHAUSTED when the queue cannot take `objects` more.
  Status RoomInQueue(std::size_t objects) const;
  StatusOr<PreparedObject> Prepare(const CloudSource& cloud) const;
  // The answer for one encoded object, its view kept for Correct under a new view_id (and
  // returned in `kept`).
  // With `track`: the view, with its evidence from the same scan, to add to a track.
  ObjectAnswer Answer(const LearnedMemory& memory, const PreparedObject& object,
                      Descriptor descriptor, std::size_t top_k, TrackView* track = nullptr);
  // Adds the view to the track and answers for the whole track.
  TrackAnswer AnswerTrack(const LearnedMemory& memory, const std::string& track_id, TrackView view,
                          std::size_t top_k);
  // The track's key views as clouds to frame again (NOT_FOUND when it is gone).
  StatusOr<std::vector<CloudSource>> KeyViewsOf(const std::string& track_id);
  // Teach's work, for Teach and for Correct by track.
  StatusOr<InsertResult> StoreSources(LearnedMemory& memory, const std::string& category,
                                      ViewSource source, std::span<const CloudSource> views,
                                      const std::string& request_id, const Caller& caller,
                                      std::size_t camera_views,
                                      std::span<const std::string> view_ids,
                                      const std::string& track_id, const std::string& object);
  StatusOr<std::vector<Descriptor>> Encode(const Caller& caller, BatchingEncoder::Arrival& arrival,
                                           std::span<const PreparedObject* const> objects) const;
  // The descriptors to store for `objects`, each under every frame of `frames`, in one Encode;
  // `own`: descriptors already encoded in an object's own frame (not encoded again).
  StatusOr<std::vector<Descriptor>> EncodeToStore(
      const Caller& caller, BatchingEncoder::Arrival& arrival,
      std::span<const PreparedObject* const> objects, StoredFrames frames,
      std::span<const Descriptor* const> own = {}) const;
  // A view sent with its own up is stored turned so that its up is the daemon's frame_up.
  std::shared_ptr<NewView> MakeView(const PreparedObject& object, Descriptor descriptor) const;
  // INVALID_ARGUMENT for a cloud with its own up on a daemon without frame_up.
  Status CheckUp(const PointCloud& cloud) const;
  StatusOr<InsertResult> Store(LearnedMemory& memory, const std::string& category,
                               ViewSource source, std::vector<NewView> views,
                               const std::string& request_id, const Caller& caller) const;

  const ServerConfig& config_;
  const Encoder& encoder_;
  const BatchingEncoder* queue_;
  NeighbourRule rule_;
  float unknown_distance_;
  RecentViews recent_;
  mutable TrackStore tracks_;  // thread safe; a usage read also drops expired tracks
  SceneStreams streams_;
};

}  // namespace orthonet
