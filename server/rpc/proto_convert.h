// Translation between the wire types (orthonet.v1) and core's, storage's and the app's types, all
// of it: the RPC handlers call these and the app, nothing else.
#pragma once

#include <grpcpp/grpcpp.h>

#include <optional>
#include <string>

#include "app/classifier_head.h"
#include "app/learned_memory.h"
#include "app/operations.h"
#include "app/recognition_pipeline.h"
#include "app/server_config.h"
#include "orthonet/core/encoders/batching_encoder.h"
#include "orthonet/core/geometry/cloud.h"
#include "orthonet/core/geometry/reference_frame.h"
#include "orthonet/core/scenes/scene_segmentation.h"
#include "orthonet/core/status.h"
#include "orthonet/v1/orthonet.pb.h"
#include "rpc/rpc_stats.h"

namespace orthonet {

// Decodes a PointCloud message (xyz + rgb, or pcd). Checks the message's own consistency; the
// geometry is checked later by ValidateCloud.
// `organized` (scenes): a depth image or organized PointCloud2 keeps its pixels, NaN where there
// is no depth (an organized PCD always does).
StatusOr<PointCloud> CloudFromProto(const v1::PointCloud& msg, bool organized = false);

void FillPose(const ReferenceFrame& frame, const std::string& frame_id, v1::Pose* pose);

// A request's scene options over the configured ones; INVALID_ARGUMENT for values out of range.
StatusOr<SceneOptions> SceneOptionsFromProto(const v1::SceneOptions& msg,
                                             const SceneOptions& configured);
void FillPlane(const Eigen::Vector4f& plane, v1::Plane* out);

// core's Status as a gRPC status (its code and message).
grpc::Status ToGrpc(const Status& status);

// Everything but memory_version (a scene answers it once, for all its objects).
void FillRecognition(const ObjectAnswer& answer, v1::RecognizeResponse* resp);
// `return_indices`: each object's indices into the frame too (RecognizeScene's option).
void FillScene(const SceneAnswer& answer, bool return_indices, v1::RecognizeSceneResponse* resp);
// Teach's and Correct's answers have the same fields.
template <typename Response>
void FillStored(const InsertResult& r, Response* resp) {
  resp->set_category(r.category);
  resp->set_created(r.created);
  resp->set_stored_views(static_cast<std::uint32_t>(r.view_ids.size()));
  resp->set_category_views(r.category_views);
  for (std::uint64_t id : r.view_ids) resp->add_view_ids(id);
  resp->set_memory_version(r.version);
}
void FillCategoryInfo(const CategoryRecord& c, v1::CategoryInfo* info);
void FillViewInfo(const ViewRecord& v, v1::ViewInfo* info);
// The view's images as PNG files; INTERNAL if OpenCV cannot encode one.
Status FillViewImages(std::uint64_t view_id, const StoredViewImages& drawn,
                      v1::GetViewImagesResponse* resp);
void FillClassifierInfo(ClassifierMode mode, const ClassifierHead& head,
                        v1::GetClassifierInfoResponse* resp);
ClassifierTrainingRequest TrainingRequestFromProto(const v1::TrainClassifierRequest& req);

// What GetMemoryInfo reports, gathered from where each fact lives.
struct MemoryInfoSources {
  const ServerConfig& config;
  const Encoder& encoder;
  const RecognitionPipeline& recognition;
  const LearnedMemory& memory;
  StoreFacts store;
  const std::string& backup_dir;
  std::string store_problem;
};
// A RecognizeScene request's stream and camera pose; nullopt without a stream. INVALID_ARGUMENT
// for a bad stream_id, a pose without one, a NaN or a rotation that is not a unit quaternion.
StatusOr<std::optional<SceneTracking>> SceneTrackingFromProto(const v1::RecognizeSceneRequest& req);

void FillMemoryInfo(const MemoryInfoSources& in, v1::GetMemoryInfoResponse* resp);
// GetStats: the RPCs' figures, the memory's size (when loaded) and the CNN queue's counters.
void FillStats(const RpcStats& stats, const LearnedMemory* memory, std::uint64_t database_bytes,
               const BatchingEncoder* queue, v1::GetStatsResponse* resp);

}  // namespace orthonet
