#include "rpc/proto_convert.h"

#include <cmath>

#include "orthonet/core/encoders/projection.h"
#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/geometry/validation.h"
#include "orthonet/core/sensors/depth_image.h"
#include "orthonet/core/sensors/point_cloud2.h"
#include "orthonet/core/status_macros.h"

namespace orthonet {
namespace {

// A point a request gives beside its clouds (a box corner, a camera position): finite and within
// the clouds' own coordinate range, so that it is a float like them (a double beyond float's
// range does not convert to one).
bool WithinCloudRange(const Eigen::Vector3d& v) {
  return v.allFinite() && v.cwiseAbs().maxCoeff() <= ValidationLimits{}.max_abs_coordinate;
}

// PointCloud.up as a unit vector; INVALID_ARGUMENT for a zero-length or non-finite one.
StatusOr<Eigen::Vector3f> UpFromProto(const v1::Vector3& v) {
  const Eigen::Vector3d up(v.x(), v.y(), v.z());
  if (!up.allFinite() || !(up.norm() > 1e-9)) {
    return InvalidArgument(
        "up must be a direction of finite numbers with a length above 0 (the "
        "way up in the cloud's coordinates, e.g. {\"z\": 1}), or left out");
  }
  return Eigen::Vector3f(up.normalized().cast<float>());
}

void Set(const Eigen::Vector3d& v, v1::Vector3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

StatusOr<PointCloud> DepthFromProto(const v1::DepthImage& msg, bool organized) {
  DepthImage image;
  image.width = msg.width();
  image.height = msg.height();
  image.encoding = msg.encoding();
  image.is_bigendian = msg.is_bigendian();
  image.step = msg.step();
  image.data = msg.data();
  image.fx = msg.fx();
  image.fy = msg.fy();
  image.cx = msg.cx();
  image.cy = msg.cy();
  image.crop_x = msg.crop_x();
  image.crop_y = msg.crop_y();
  image.mask = msg.mask();
  image.rgb = msg.rgb();
  image.min_depth = msg.min_depth();
  image.max_depth = msg.max_depth();
  return CloudFromDepthImage(image, 16'000'000, organized);
}

StatusOr<PointCloud> PointCloud2FromProto(const v1::PointCloud2& msg, bool organized) {
  PointCloud2Layout layout;
  layout.height = msg.height();
  layout.width = msg.width();
  for (const v1::PointField& f : msg.fields()) {
    if (f.datatype() > 255) {
      return InvalidArgument("point_cloud2 field '" + f.name() + "' has datatype " +
                             std::to_string(f.datatype()) +
                             "; sensor_msgs/PointField's are 1 to 8");
    }
    layout.fields.push_back(
        {f.name(), f.offset(), static_cast<std::uint8_t>(f.datatype()), f.count()});
  }
  layout.is_bigendian = msg.is_bigendian();
  layout.point_step = msg.point_step();
  layout.row_step = msg.row_step();
  layout.data = msg.data();
  layout.is_dense = msg.is_dense();
  return CloudFromPointCloud2(layout, 16'000'000, organized);
}

}  // namespace

StatusOr<PointCloud> CloudFromProto(const v1::PointCloud& msg, bool organized) {
  const bool has_xyz = msg.xyz_size() > 0, has_pcd = !msg.pcd().empty();
  const bool has_depth = msg.has_depth(), has_pc2 = msg.has_point_cloud2();
  if (has_xyz + has_pcd + has_depth + has_pc2 > 1) {
    return InvalidArgument(
        "cloud has more than one of xyz, pcd, depth and point_cloud2 set; send one of them");
  }
  if ((has_depth || has_pc2) && !msg.rgb().empty()) {
    return InvalidArgument(
        "rgb is only read with xyz; a depth image has its own rgb, a point_cloud2 its rgb field");
  }
  PointCloud cloud;
  if (has_depth || has_pc2) {
    StatusOr<PointCloud> decoded = has_depth ? DepthFromProto(msg.depth(), organized)
                                             : PointCloud2FromProto(msg.point_cloud2(), organized);
    if (!decoded.ok()) return decoded.status();
    cloud = std::move(decoded).value();
  } else if (has_pcd) {
    if (!msg.rgb().empty()) {
      return InvalidArgument("rgb is only read with xyz; a PCD file carries its own colour fields");
    }
    StatusOr<PointCloud> decoded = DecodePcd(msg.pcd());
    if (!decoded.ok()) return decoded.status();
    cloud = std::move(decoded).value();
  } else {
    if (msg.xyz_size() % 3 != 0) {
      return InvalidArgument("xyz has " + std::to_string(msg.xyz_size()) +
                             " values, not a multiple of 3 (x, y, z per point)");
    }
    cloud = CloudFromXyz(msg.xyz().data(), static_cast<std::size_t>(msg.xyz_size()));
    const std::string& rgb = msg.rgb();
    if (!rgb.empty()) {
      if (rgb.size() != cloud.size() * 3) {
        return InvalidArgument("rgb has " + std::to_string(rgb.size()) + " bytes for " +
                               std::to_string(cloud.size()) +
                               " points; send 3 bytes (r, g, b) per point or none");
      }
      cloud.rgb.resize(cloud.size());
      for (std::size_t i = 0; i < cloud.size(); ++i) {
        for (int k = 0; k < 3; ++k) cloud.rgb[i][k] = static_cast<std::uint8_t>(rgb[3 * i + k]);
      }
    }
  }
  cloud.frame_id = msg.frame_id();
  if (msg.has_up()) {
    ORTHONET_ASSIGN_OR_RETURN(cloud.up, UpFromProto(msg.up()));
  }
  return cloud;
}

void FillPose(const ReferenceFrame& frame, const std::string& frame_id, v1::Pose* pose) {
  Set(frame.origin, pose->mutable_position());
  Eigen::Quaterniond q = frame.orientation();
  // q and -q are the same rotation: report the one with w >= 0 (and no negative zeros).
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  q.coeffs() += Eigen::Vector4d::Zero();
  pose->mutable_orientation()->set_x(q.x());
  pose->mutable_orientation()->set_y(q.y());
  pose->mutable_orientation()->set_z(q.z());
  pose->mutable_orientation()->set_w(q.w());
  Set(frame.size(), pose->mutable_size());
  Set(frame.box_center(), pose->mutable_box_center());
  pose->set_frame_id(frame_id);
}

StatusOr<SceneOptions> SceneOptionsFromProto(const v1::SceneOptions& msg,
                                             const SceneOptions& configured) {
  SceneOptions o = configured;
  auto finite = [](float v) { return std::isfinite(v) && v >= 0; };
  if (msg.max_objects() > 0) {
    if (msg.max_objects() > configured.max_objects) {
      return InvalidArgument(
          "options.max_objects is " + std::to_string(msg.max_objects()) +
          "; at most scene_max_objects = " + std::to_string(configured.max_objects));
    }
    o.max_objects = msg.max_objects();
  }
  if (!finite(msg.min_object_size()) || !finite(msg.max_object_size())) {
    return InvalidArgument("options.min_object_size and max_object_size must be >= 0 (0: config)");
  }
  if (msg.min_object_size() > 0) o.min_object_size = msg.min_object_size();
  if (msg.max_object_size() > 0) o.max_object_size = msg.max_object_size();
  if (o.min_object_size >= o.max_object_size) {
    return InvalidArgument("options: min_object_size must be below max_object_size");
  }
  if (msg.min_object_points() > 0) o.min_object_points = msg.min_object_points();
  if (o.min_object_points > o.max_object_points) {
    return InvalidArgument("options.min_object_points is above scene_max_object_points");
  }
  if (msg.has_roi_min() != msg.has_roi_max()) {
    return InvalidArgument("options: give both roi_min and roi_max, or neither");
  }
  if (msg.has_roi_min()) {
    const Eigen::Vector3d lo(msg.roi_min().x(), msg.roi_min().y(), msg.roi_min().z());
    const Eigen::Vector3d hi(msg.roi_max().x(), msg.roi_max().y(), msg.roi_max().z());
    if (!WithinCloudRange(lo) || !WithinCloudRange(hi) || !(lo.array() <= hi.array()).all()) {
      return InvalidArgument(
          "options: the region of interest needs finite roi_min <= roi_max, each coordinate "
          "within +-1e9 as a cloud's");
    }
    o.roi_min = lo.cast<float>();
    o.roi_max = hi.cast<float>();
  }
  if (msg.has_plane()) {
    const Eigen::Vector4f p(msg.plane().a(), msg.plane().b(), msg.plane().c(), msg.plane().d());
    if (!p.allFinite() || p.head<3>().norm() == 0) {
      return InvalidArgument("options.plane needs a finite, non-zero normal (a, b, c)");
    }
    o.plane = p;
  }
  return o;
}

void FillPlane(const Eigen::Vector4f& plane, v1::Plane* out) {
  out->set_a(plane[0]);
  out->set_b(plane[1]);
  out->set_c(plane[2]);
  out->set_d(plane[3]);
}

namespace {

grpc::StatusCode ToGrpc(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return grpc::StatusCode::OK;
    case StatusCode::kInvalidArgument:
      return grpc::StatusCode::INVALID_ARGUMENT;
    case StatusCode::kNotFound:
      return grpc::StatusCode::NOT_FOUND;
    case StatusCode::kAlreadyExists:
      return grpc::StatusCode::ALREADY_EXISTS;
    case StatusCode::kFailedPrecondition:
      return grpc::StatusCode::FAILED_PRECONDITION;
    case StatusCode::kResourceExhausted:
      return grpc::StatusCode::RESOURCE_EXHAUSTED;
    case StatusCode::kDeadlineExceeded:
      return grpc::StatusCode::DEADLINE_EXCEEDED;
    case StatusCode::kUnavailable:
      return grpc::StatusCode::UNAVAILABLE;
    case StatusCode::kInternal:
      return grpc::StatusCode::INTERNAL;
    case StatusCode::kCancelled:
      return grpc::StatusCode::CANCELLED;
  }
  return grpc::StatusCode::UNKNOWN;
}

}  // namespace

grpc::Status ToGrpc(const Status& s) {
  return s.ok() ? grpc::Status::OK : grpc::Status(ToGrpc(s.code()), s.message());
}

namespace {

void FillCandidates(const std::vector<Neighbour>& candidates,
                    google::protobuf::RepeatedPtrField<v1::Candidate>* out) {
  for (const Neighbour& n : candidates) {
    v1::Candidate* cand = out->Add();
    cand->set_category(n.category);
    cand->set_distance(n.distance);
    cand->set_nearest_view(n.view_id);
  }
}

}  // namespace

void FillRecognition(const ObjectAnswer& r, v1::RecognizeResponse* resp) {
  const Classification& c = r.classification;
  resp->set_category(c.category);
  resp->set_known(c.known);
  resp->set_distance(c.distance);
  resp->set_confidence(c.confidence);
  resp->set_novelty(c.novelty);
  FillCandidates(c.candidates, resp->mutable_candidates());
  FillPose(r.frame, r.frame_id, resp->mutable_pose());
  resp->set_view_id(r.view_id);
  resp->set_decided_by(r.head_decided ? v1::DECIDER_HEAD : v1::DECIDER_MEMORY);
  resp->set_head_probability(r.head_probability);
  if (r.track) {
    const Classification& f = r.track->classification;
    v1::TrackAnswer* t = resp->mutable_track();
    t->set_track_id(r.track->track_id);
    t->set_category(f.category);
    t->set_known(f.known);
    t->set_confidence(f.confidence);
    t->set_novelty(f.novelty);
    FillCandidates(f.candidates, t->mutable_candidates());
    t->set_views(static_cast<std::uint32_t>(r.track->views));
    t->set_restarted(r.track->restarted);
  }
}

void FillScene(const SceneAnswer& r, bool return_indices, v1::RecognizeSceneResponse* resp) {
  const SceneSegmentation& s = r.segmentation;
  FillPlane(s.plane.coefficients, resp->mutable_plane());
  resp->set_plane_inliers(s.plane.inliers);
  resp->set_plane_given(s.plane.given);
  for (const SceneAnswer::Object& o : r.objects) {
    v1::SceneObject* out = resp->add_objects();
    FillRecognition(o.recognized, out->mutable_recognition());
    out->set_points(static_cast<std::uint32_t>(o.indices.size()));
    if (return_indices) out->mutable_indices()->Add(o.indices.begin(), o.indices.end());
    if (o.recognized.track) out->set_track_id(o.recognized.track->track_id);
  }
  resp->set_diagnosis(s.diagnosis);
  resp->set_memory_version(r.memory_version);
  resp->set_scene_points(r.scene_points);
  resp->set_finite_points(s.finite_points);
  resp->set_above_points(s.above_points);
  resp->set_too_small(static_cast<std::uint32_t>(s.too_small));
  resp->set_too_large(static_cast<std::uint32_t>(s.too_large));
  resp->set_beyond_max(static_cast<std::uint32_t>(s.beyond_max));
  resp->set_refused(static_cast<std::uint32_t>(r.refused));
  resp->set_organized(s.organized);
  v1::SceneTimings* t = resp->mutable_timings();
  t->set_decode_ms(r.decode_ms);
  t->set_filter_ms(s.timings.filter_ms);
  t->set_plane_ms(s.timings.plane_ms);
  t->set_above_ms(s.timings.above_ms);
  t->set_cluster_ms(s.timings.cluster_ms);
  t->set_prepare_ms(r.prepare_ms);
  t->set_encode_ms(r.encode_ms);
  t->set_classify_ms(r.classify_ms);
}

StatusOr<std::optional<SceneTracking>> SceneTrackingFromProto(
    const v1::RecognizeSceneRequest& req) {
  if (req.stream_id().empty()) {
    if (req.has_world_from_camera()) {
      return InvalidArgument(
          "world_from_camera needs a stream_id (the stream whose objects it follows)");
    }
    return std::optional<SceneTracking>();
  }
  SceneTracking out;
  out.stream_id = req.stream_id();
  if (out.stream_id.size() > 100) {
    return InvalidArgument("stream_id must be at most 100 characters (it has " +
                           std::to_string(out.stream_id.size()) + ")");
  }
  if (Status s = ValidateTrackId(out.stream_id); !s.ok()) {
    return InvalidArgument("stream_id may hold letters, digits and \"_-.:/\" only; '" +
                           out.stream_id + "' does not");
  }
  if (!req.has_world_from_camera()) return std::optional<SceneTracking>(std::move(out));
  const v1::Vector3& t = req.world_from_camera().translation();
  const v1::Quaternion& q = req.world_from_camera().rotation();
  const Eigen::Vector3d translation(t.x(), t.y(), t.z());
  Eigen::Quaterniond rotation(q.w(), q.x(), q.y(), q.z());
  if (!translation.allFinite() || !rotation.coeffs().allFinite()) {
    return InvalidArgument("world_from_camera has a NaN or infinite value");
  }
  if (!WithinCloudRange(translation)) {
    return InvalidArgument(
        "world_from_camera.translation must be within +-1e9 in each coordinate, as a cloud's");
  }
  const double norm = rotation.norm();
  if (std::abs(norm - 1.0) > 0.01) {
    return InvalidArgument(
        "world_from_camera.rotation must be a unit quaternion (x, y, z, w), "
        "its norm is " +
        std::to_string(norm) + "; an unset rotation is not the identity: send w = 1");
  }
  out.world_from_camera = Eigen::Translation3d(translation) * rotation.normalized();
  return std::optional<SceneTracking>(std::move(out));
}

}  // namespace orthonet
