#include "app/recognition_pipeline.h"

#include <algorithm>
#include <numeric>

#include "app/request_limits.h"
#include "app/stored_view_cloud.h"

#include <Eigen/Geometry>

#include "orthonet/core/geometry/visible_points.h"
#include "orthonet/core/memory/category_label.h"
#include "orthonet/core/memory/key_views.h"
#include "orthonet/core/status_macros.h"

namespace orthonet {
namespace {

Status CheckRequestId(const std::string& id) {
  if (id.size() > kMaxNameLength) {
    return InvalidArgument("request_id is longer than " + kMaxNameLengthText + " characters");
  }
  return Status::Ok();
}

Status CheckObjectName(const std::string& object) {
  if (object.size() > kMaxNameLength) {
    return InvalidArgument("object is longer than " + kMaxNameLengthText + " bytes");
  }
  if (std::any_of(object.begin(), object.end(),
                  [](char c) { return static_cast<unsigned char>(c) < 0x20 || c == 0x7f; })) {
    return InvalidArgument("object may not hold control characters (a name such as \"mug_3\")");
  }
  return Status::Ok();
}

// config's neighbours and vote_rule; "auto" (unset) takes the encoder's.
NeighbourRule ResolveNeighbourRule(const ServerConfig& config, const Encoder& encoder) {
  NeighbourRule rule = encoder.default_neighbour_rule();
  if (config.neighbours) rule.neighbours = *config.neighbours;
  if (config.vote_rule) rule.vote = *config.vote_rule;
  return rule;
}

TrackLimits TrackLimitsOf(const ServerConfig& config) {
  TrackLimits limits;
  limits.max_tracks = config.track_max;
  limits.views_per_track = config.track_views;
  limits.ttl = std::chrono::seconds(config.track_ttl_seconds);
  limits.max_bytes = std::size_t{config.track_memory_mb} << 20;
  return limits;
}

StreamLimits StreamLimitsOf(const ServerConfig& config) {
  StreamLimits limits;
  limits.max_streams = config.stream_max;
  limits.max_missed = config.stream_missed_frames;
  limits.gate = config.stream_gate;
  limits.ttl = std::chrono::seconds(config.track_ttl_seconds);
  return limits;
}

}  // namespace

RecognitionPipeline::RecognitionPipeline(const ServerConfig& config, const Encoder& encoder,
                                         const BatchingEncoder* queue)
    : config_(config),
      encoder_(encoder),
      queue_(queue),
      rule_(ResolveNeighbourRule(config, encoder)),
      unknown_distance_(config.unknown_distance.value_or(encoder.default_unknown_distance())),
      recent_(config.recent_views, std::chrono::seconds(config.recent_views_ttl_seconds)),
      tracks_(TrackLimitsOf(config)),
      streams_(StreamLimitsOf(config)) {}

Status RecognitionPipeline::RoomInQueue(std::size_t objects) const {
  return queue_ ? queue_->CheckRoom(objects) : Status::Ok();
}

Status RecognitionPipeline::CheckUp(const PointCloud& cloud) const {
  if (!cloud.up || config_.frame.up) return Status::Ok();
  return InvalidArgument(
      "this daemon frames objects by their principal axes (frame_up none), so its memory cannot "
      "use a cloud's up; leave up out, or start orthonetd with frame_up set (e.g. --frame-up "
      "0,0,1) and --reencode its memory");
}

StatusOr<PreparedObject> RecognitionPipeline::Prepare(const CloudSource& cloud) const {
  ORTHONET_ASSIGN_OR_RETURN(PointCloud decoded, cloud());
  ORTHONET_RETURN_IF_ERROR(CheckUp(decoded));
  return PrepareObject(std::move(decoded), config_.limits, config_.cleanup, config_.frame);
}

std::shared_ptr<NewView> RecognitionPipeline::MakeView(const PreparedObject& object,
                                                       Descriptor descriptor) const {
  auto view = std::make_shared<NewView>();
  view->descriptor = std::move(descriptor);
  const PointCloud& received = object.as_received();  // stored as received (see PreparedObject)
  view->xyz = CloudToXyz(received);
  if (received.up && config_.frame.up) {
    // Turned so that its up is frame_up: a re-encode, or a Teach of this recent view, frames it
    // as it was framed here (the upright frame turns with the cloud).
    const Eigen::Matrix3f turn = Eigen::Quaternionf::FromTwoVectors(
                                     *received.up, config_.frame.up->normalized().cast<float>())
                                     .toRotationMatrix();
    Eigen::Map<Eigen::Matrix3Xf> points(view->xyz.data(), 3,
                                        static_cast<Eigen::Index>(view->xyz.size() / 3));
    points = turn * points;
  }
  for (const auto& c : received.rgb) view->rgb.insert(view->rgb.end(), c.begin(), c.end());
  view->frame_id = received.frame_id;
  return view;
}

StatusOr<std::vector<Descriptor>> RecognitionPipeline::Encode(
    const Caller& caller, BatchingEncoder::Arrival& arrival,
    std::span<const PreparedObject* const> objects) const {
  StatusOr<std::vector<Descriptor>> d = queue_
                                            ? queue_->Submit(objects, caller.deadline, &arrival)
                                            : encoder_.EncodeBatchBefore(objects, caller.deadline);
  if (!d.ok()) return d;
  // Before the memory or the database sees it: a value the memory cannot hold would make the
  // view unfindable (and a query unanswerable), so the request fails and nothing is stored.
  for (const Descriptor& one : *d) {
    ORTHONET_RETURN_IF_ERROR(CheckRepresentable(one, config_.memory_precision));
  }
  return d;
}

StatusOr<std::vector<Descriptor>> RecognitionPipeline::EncodeToStore(
    const Caller& caller, BatchingEncoder::Arrival& arrival,
    std::span<const PreparedObject* const> objects, StoredFrames frames,
    std::span<const Descriptor* const> own) const {
  return EncodeForMemory(
      objects, frames,
      [&](std::span<const PreparedObject* const> all) { return Encode(caller, arrival, all); },
      own);
}

ObjectAnswer RecognitionPipeline::Answer(const LearnedMemory& memory, const PreparedObject& object,
                                         Descriptor descriptor, std::size_t top_k,
                                         TrackView* track) {
  std::shared_ptr<NewView> view = MakeView(object, std::move(descriptor));
  ObjectAnswer out;
  const std::size_t k = top_k == 0 ? 3 : top_k;
  if (track) {
    out.classification =
        memory.ClassifyWithEvidence(view->descriptor, k, unknown_distance_, rule_.neighbours,
                                    rule_.vote, &track->evidence, &out.memory_version);
    track->evidence_version = out.memory_version;
    track->view = view;
  } else {
    out.classification = memory.Classify(view->descriptor, k, unknown_distance_, rule_.neighbours,
                                         rule_.vote, &out.memory_version);
  }
  // The head decides among its own categories; a category taught after its training (the
  // memory's answer is one it does not know) and an unknown object stay the memory's.
  Classification& c = out.classification;
  if (config_.classifier != ClassifierMode::kMemory && c.known) {
    if (std::optional<HeadDecision> d = memory.head().Decide(view->descriptor, c.category)) {
      c.category = d->category;
      c.confidence = d->probability;
      out.head_decided = true;
      out.head_probability = d->probability;
    }
  }
  out.frame = object.frame;
  out.frame_id = object.cloud.frame_id;
  out.points = object.as_received().size();
  out.points_used = object.cloud.size();
  out.view_id = recent_.Put(std::move(view));
  return out;
}

TrackAnswer RecognitionPipeline::AnswerTrack(const LearnedMemory& memory,
                                             const std::string& track_id, TrackView view,
                                             std::size_t top_k) {
  TrackAnswer out;
  out.track_id = track_id;
  std::vector<TrackView> views = tracks_.Add(track_id, std::move(view), &out.restarted);
  TrackFusionOptions fusion;
  fusion.fusion = config_.track_fusion;
  fusion.rank_by_mean = rule_.neighbours > 1 && rule_.vote == VoteRule::kLocalMean;
  out.classification = memory.ClassifyTrack(views, top_k == 0 ? 3 : top_k, unknown_distance_,
                                            rule_.neighbours, fusion);
  out.views = views.size();
  tracks_.UpdateEvidence(track_id, views);  // the next call scores only its own view
  return out;
}

StatusOr<std::vector<CloudSource>> RecognitionPipeline::KeyViewsOf(const std::string& track_id) {
  ORTHONET_RETURN_IF_ERROR(ValidateTrackId(track_id));
  ORTHONET_ASSIGN_OR_RETURN(std::vector<TrackView> views, tracks_.Get(track_id));
  std::vector<std::span<const float>> descriptors;
  for (const TrackView& v : views) descriptors.push_back(v.view->descriptor);
  std::vector<CloudSource> sources;
  for (std::size_t i : SelectKeyViews(descriptors, config_.distance, config_.track_key_views)) {
    std::shared_ptr<const NewView> view = views[i].view;
    sources.push_back([view]() -> StatusOr<PointCloud> {
      return CloudOfView(view->xyz, view->rgb, view->frame_id);
    });
  }
  return sources;
}

Status RecognitionPipeline::CheckHead(const LearnedMemory& memory) const {
  if (config_.classifier != ClassifierMode::kHead || memory.head().ready()) return Status::Ok();
  const std::string problem = memory.head().status().problem;
  return FailedPrecondition(
      "classifier = head but no trained head is loaded" +
      (problem.empty() ? std::string() : " (" + problem + ")") +
      ": call TrainClassifier, or run with classifier = auto to let the memory answer meanwhile");
}

StatusOr<ObjectAnswer> RecognitionPipeline::Recognize(const LearnedMemory& memory,
                                                      const CloudSource& cloud, std::size_t top_k,
                                                      const Caller& caller,
                                                      const std::string& track_id) {
  if (!track_id.empty()) ORTHONET_RETURN_IF_ERROR(ValidateTrackId(track_id));
  ORTHONET_RETURN_IF_ERROR(CheckHead(memory));
  ORTHONET_RETURN_IF_ERROR(RoomInQueue(1));
  BatchingEncoder::Arrival arrival(queue_);
  ORTHONET_ASSIGN_OR_RETURN(PreparedObject object, Prepare(cloud));
  const PreparedObject* one[] = {&object};
  ORTHONET_ASSIGN_OR_RETURN(std::vector<Descriptor> descriptor, Encode(caller, arrival, one));
  if (track_id.empty()) return Answer(memory, object, std::move(descriptor.front()), top_k);
  TrackView view;
  ObjectAnswer out = Answer(memory, object, std::move(descriptor.front()), top_k, &view);
  out.track = AnswerTrack(memory, track_id, std::move(view), top_k);
  return out;
}

StatusOr<SceneAnswer> RecognitionPipeline::RecognizeScene(const LearnedMemory& memory,
                                                          const CloudSource& scene,
                                                          const SceneOptions& options,
                                                          std::size_t top_k, const Caller& caller,
                                                          const SceneTracking* tracking) {
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  };
  ORTHONET_RETURN_IF_ERROR(CheckHead(memory));
  // A full queue refuses before the scene is even decoded; its objects are counted once known.
  ORTHONET_RETURN_IF_ERROR(RoomInQueue(1));
  SceneAnswer out;
  out.memory_version = memory.version();
  auto t0 = Clock::now();
  ORTHONET_ASSIGN_OR_RETURN(PointCloud cloud, scene());
  ORTHONET_RETURN_IF_ERROR(CheckUp(cloud));
  out.scene_points = cloud.size();
  out.decode_ms = ms(t0);
  ORTHONET_ASSIGN_OR_RETURN(out.segmentation, SegmentScene(cloud, options));
  std::vector<SceneObject> segments = std::move(out.segmentation.objects);
  out.segmentation.objects.clear();
  if (segments.empty()) return out;

  t0 = Clock::now();
  std::vector<PreparedObject> objects;
  std::vector<std::vector<std::uint32_t>> indices;
  const CleanupOptions cleanup = SceneObjectCleanup(config_.cleanup);
  for (SceneObject& segment : segments) {
    segment.cloud.up = cloud.up;  // the scene's objects share its up
    StatusOr<PreparedObject> object =
        PrepareObject(std::move(segment.cloud), config_.limits, cleanup, config_.frame);
    if (!object.ok()) {
      ++out.refused;
      continue;
    }
    objects.push_back(std::move(object).value());
    indices.push_back(std::move(segment.indices));
  }
  out.prepare_ms = ms(t0);
  if (objects.empty()) {
    out.segmentation.diagnosis = std::to_string(out.refused) +
                                 " clusters were found above the table, but none could be "
                                 "described as an object (too few points, or a line of points)";
    return out;
  }
  ORTHONET_RETURN_IF_ERROR(RoomInQueue(objects.size()));
  BatchingEncoder::Arrival arrival(queue_);
  std::vector<const PreparedObject*> batch;
  for (const PreparedObject& o : objects) batch.push_back(&o);
  t0 = Clock::now();
  ORTHONET_ASSIGN_OR_RETURN(std::vector<Descriptor> descriptors, Encode(caller, arrival, batch));
  out.encode_ms = ms(t0);
  t0 = Clock::now();
  std::vector<TrackView> views(objects.size());
  for (std::size_t i = 0; i < objects.size(); ++i) {
    out.objects.push_back({Answer(memory, objects[i], std::move(descriptors[i]), top_k,
                                  tracking ? &views[i] : nullptr),
                           std::move(indices[i])});
  }
  if (tracking) {
    // Boxes in the fixed frame, matched to the stream's; each object's view joins its track.
    std::vector<WorldBox> boxes;
    for (const SceneAnswer::Object& o : out.objects) {
      const ReferenceFrame& f = o.recognized.frame;
      boxes.push_back({(tracking->world_from_camera * f.box_center()).cast<float>(),
                       static_cast<float>(f.size().norm())});
    }
    const std::vector<std::string> ids = streams_.Associate(tracking->stream_id, boxes);
    for (std::size_t i = 0; i < out.objects.size(); ++i) {
      out.objects[i].recognized.track = AnswerTrack(memory, ids[i], std::move(views[i]), top_k);
    }
  }
  out.classify_ms = ms(t0);
  return out;
}

StatusOr<InsertResult> RecognitionPipeline::Store(LearnedMemory& memory,
                                                  const std::string& category, ViewSource source,
                                                  std::vector<NewView> views,
                                                  const std::string& request_id,
                                                  const Caller& caller) const {
  // A request whose deadline has passed is not applied: the caller has stopped waiting.
  if (caller.cancelled() || std::chrono::steady_clock::now() > caller.deadline) {
    return DeadlineExceeded("deadline passed before the views were stored");
  }
  return memory.Store(category, source, views, caller.client, request_id);
}

StatusOr<InsertResult> RecognitionPipeline::Teach(
    LearnedMemory& memory, const std::string& category, std::span<const CloudSource> views,
    const std::string& request_id, const Caller& caller, std::size_t camera_views,
    std::span<const std::string> view_ids, const std::string& track_id, const std::string& object) {
  return StoreSources(memory, category, ViewSource::kTeach, views, request_id, caller, camera_views,
                      view_ids, track_id, object);
}

StatusOr<InsertResult> RecognitionPipeline::StoreSources(
    LearnedMemory& memory, const std::string& category, ViewSource source,
    std::span<const CloudSource> views, const std::string& request_id, const Caller& caller,
    std::size_t camera_views, std::span<const std::string> view_ids, const std::string& track_id,
    const std::string& object) {
  ORTHONET_RETURN_IF_ERROR(ValidateCategoryLabel(category));
  ORTHONET_RETURN_IF_ERROR(CheckObjectName(object));
  if (camera_views > kMaxCameraViews) {
    return InvalidArgument("camera_views is " + std::to_string(camera_views) + "; at most " +
                           std::to_string(kMaxCameraViews));
  }
  ORTHONET_RETURN_IF_ERROR(CheckRequestId(request_id));
  if (views.empty() && view_ids.empty() && track_id.empty()) {
    return InvalidArgument("views, view_ids and track_id are empty; send at least one view");
  }
  std::vector<CloudSource> track_views;
  if (!track_id.empty()) {
    ORTHONET_ASSIGN_OR_RETURN(track_views, KeyViewsOf(track_id));
  }
  const std::size_t asked = views.size() + view_ids.size() + track_views.size();
  if (asked > config_.max_views_per_request) {
    return InvalidArgument("too many views (" + std::to_string(asked) + "); at most " +
                           std::to_string(config_.max_views_per_request) +
                           " per Teach, split them over several calls");
  }
  // Every view is checked before any is encoded, and all are encoded in one batch (one CNN
  // forward for all views, in all their stored frames).
  const StoredFrames frames = memory.frames();
  // Recent views are taught from their clouds as received (stored with the view), framed again.
  std::vector<CloudSource> sources(views.begin(), views.end());
  for (const std::string& id : view_ids) {
    std::shared_ptr<const NewView> recent = recent_.Get(id);
    if (!recent) {
      return NotFound("view_id '" + id + "' is unknown or has expired (recent views are kept " +
                      std::to_string(config_.recent_views_ttl_seconds) +
                      " s); recognize the object again or send its cloud (nothing was stored)");
    }
    sources.push_back([recent]() -> StatusOr<PointCloud> {
      return CloudOfView(recent->xyz, recent->rgb, recent->frame_id);
    });
  }
  sources.insert(sources.end(), track_views.begin(), track_views.end());
  ORTHONET_RETURN_IF_ERROR(RoomInQueue(sources.size() * (1 + camera_views) * FrameCount(frames)));
  BatchingEncoder::Arrival arrival(queue_);
  std::vector<PreparedObject> objects;
  objects.reserve(sources.size() * (1 + camera_views));
  for (std::size_t i = 0; i < sources.size(); ++i) {
    StatusOr<PreparedObject> object = Prepare(sources[i]);
    if (!object.ok()) {
      const std::size_t recent = views.size() + view_ids.size();
      const std::string which =
          i < views.size() ? "views[" + std::to_string(i) + "]"
          : i < recent     ? "view_ids[" + std::to_string(i - views.size()) + "]"
                           : "track " + track_id + " key view " + std::to_string(i - recent);
      return Status(object.status().code(),
                    which + ": " + object.status().message() + " (nothing was stored)");
    }
    objects.push_back(std::move(object).value());
  }
  const std::size_t sent = objects.size();
  std::vector<std::size_t> origin(sent);  // per object: the sent view it is (or was seen from)
  std::iota(origin.begin(), origin.end(), std::size_t{0});
  const CleanupOptions cut_cleanup = CutViewCleanup(config_.cleanup);
  for (std::size_t i = 0; i < sent && camera_views > 0; ++i) {
    const PointCloud& whole = objects[i].cloud;  // cleaned: no stray point hides the object
    // Seen from above its own up where it came with one (and stored turned like it).
    const std::optional<Eigen::Vector3f> up = objects[i].as_received().up;
    const Eigen::Vector3d above = up ? up->cast<double>() : config_.frame.above();
    for (const Eigen::Vector3d& eye : HemisphereViewpoints(whole, camera_views, 3.0, above)) {
      PointCloud part = VisiblePart(whole, eye);
      part.up = up;
      StatusOr<PreparedObject> seen =
          PrepareObject(std::move(part), config_.limits, cut_cleanup, config_.frame);
      if (seen.ok()) {
        objects.push_back(std::move(seen).value());
        origin.push_back(i);
      }
    }
  }
  std::vector<const PreparedObject*> batch;
  for (const PreparedObject& o : objects) batch.push_back(&o);
  ORTHONET_ASSIGN_OR_RETURN(std::vector<Descriptor> descriptors,
                            EncodeToStore(caller, arrival, batch, frames));
  std::vector<NewView> stored;
  stored.reserve(objects.size());
  // Unless the call names its object, a track is one object seen over time (its key views are
  // filed together, under a name of their own, as two Teach calls by one track id may be of two
  // objects), and so is a complete model with the camera views seen of it.
  const std::size_t first_track_view = views.size() + view_ids.size();
  const std::string track_object = track_id.empty() ? "" : "track " + track_id + " " + RandomId();
  std::vector<std::string> model_object(sent);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    stored.push_back(std::move(*MakeView(objects[i], std::move(descriptors[i]))));
    const std::size_t from = origin[i];
    if (!object.empty()) {
      stored.back().object = object;
    } else if (from >= first_track_view) {
      stored.back().object = track_object;
    } else if (camera_views > 0) {
      if (model_object[from].empty()) model_object[from] = "model " + RandomId();
      stored.back().object = model_object[from];
    }
  }
  return Store(memory, category, source, std::move(stored), request_id, caller);
}

StatusOr<InsertResult> RecognitionPipeline::Correct(
    LearnedMemory& memory, const std::string& category, const std::string& view_id,
    const CloudSource* cloud, const std::string& request_id, const Caller& caller,
    const std::string& track_id) {
  if (!track_id.empty()) {
    if (!view_id.empty() || cloud) {
      return InvalidArgument("give one of view_id, cloud and track_id");
    }
    return StoreSources(memory, category, ViewSource::kCorrect, {}, request_id, caller, 0, {},
                        track_id, {});
  }
  ORTHONET_RETURN_IF_ERROR(ValidateCategoryLabel(category));
  ORTHONET_RETURN_IF_ERROR(CheckRequestId(request_id));
  const StoredFrames frames = memory.frames();
  std::shared_ptr<const NewView> recent;
  if (!view_id.empty()) {
    recent = recent_.Get(view_id);
    if (!recent && !cloud) {
      return NotFound(
          "view_id '" + view_id + "' is unknown or has expired (recent views are kept " +
          std::to_string(config_.recent_views_ttl_seconds) + " s); resend the object in cloud");
    }
  } else if (!cloud) {
    return InvalidArgument(
        "give the view_id of a recent Recognize, the object's cloud or a track_id");
  }
  std::vector<NewView> views;
  if (recent && frames == StoredFrames::kObject) {
    views.push_back(*recent);  // its Recognize encoded it in its own frame: what is stored
  } else {
    // A recent view holds only its own frame's descriptor; under more stored frames its cloud
    // (validated by its Recognize) is framed again the same way and encoded in the other frames.
    const std::size_t encodes = FrameCount(frames) - (recent ? 1 : 0);
    ORTHONET_RETURN_IF_ERROR(RoomInQueue(encodes));
    BatchingEncoder::Arrival arrival(queue_);
    StatusOr<PreparedObject> object =
        recent ? PrepareObject(CloudOfView(recent->xyz, recent->rgb, recent->frame_id),
                               config_.limits, config_.cleanup, config_.frame)
               : Prepare(*cloud);
    if (!object.ok()) return object.status();
    const PreparedObject* one[] = {&*object};
    const Descriptor* own[] = {recent ? &recent->descriptor : nullptr};
    ORTHONET_ASSIGN_OR_RETURN(std::vector<Descriptor> d,
                              EncodeToStore(caller, arrival, one, frames, own));
    if (recent) {  // its xyz, colours and frame_id, with the descriptors of every frame
      views.push_back(
          NewView{std::move(d.front()), recent->xyz, recent->rgb, recent->frame_id, {}});
    } else {
      views.push_back(std::move(*MakeView(*object, std::move(d.front()))));
    }
  }
  return Store(memory, category, ViewSource::kCorrect, std::move(views), request_id, caller);
}

}  // namespace orthonet
