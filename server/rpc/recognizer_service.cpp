#include "rpc/recognizer_service.h"

#include <algorithm>
#include <chrono>
#include <optional>

#include "app/request_limits.h"
#include "orthonet/core/encoders/batching_encoder.h"
#include "orthonet/core/memory/category_label.h"
#include "orthonet/v1/status_code_name.h"
#include "rpc/proto_convert.h"
#include "rpc/rpc_guard.h"

namespace orthonet {
namespace {

const grpc::Status kNoViewId(grpc::StatusCode::INVALID_ARGUMENT,
                             "view_id is missing; GetCategory lists a category's view ids");
// GetStreamFrame's NOT_FOUND: which streams have a frame, or why none has.
Status NoStreamFrame(const std::string& stream, const StreamFrames& frames) {
  if (!frames.enabled()) {
    return NotFound("no stream frames are kept (stream_frames_mb = 0)");
  }
  std::string kept;
  for (const std::string& s : frames.Streams()) kept += (kept.empty() ? "" : ", ") + s;
  return NotFound("no frame of stream '" + stream + "' is kept; streams with a frame: " +
                  (kept.empty() ? "none (a RecognizeScene with stream_id keeps its frame)" : kept));
}

const grpc::Status kLoading(grpc::StatusCode::UNAVAILABLE,
                            "orthonetd is still loading its memory; retry shortly");
const grpc::Status kShuttingDown(grpc::StatusCode::UNAVAILABLE,
                                 "orthonetd is shutting down; retry once it is back (nothing of "
                                 "this request was applied)");

// The client name stored with a view: the "orthonet-client" metadata if sent, else the peer.
std::string ClientName(const grpc::ServerContext* ctx) {
  const auto& md = ctx->client_metadata();
  auto it = md.find("orthonet-client");
  if (it != md.end())
    return std::string(it->second.data(), std::min(it->second.size(), kMaxNameLength));
  return ctx->peer();
}

// The log line's detail of a Teach or Correct.
std::string StoredDetail(const InsertResult& r, const std::string& request_id) {
  return "category=" + r.category + " views=" + std::to_string(r.view_ids.size()) +
         (r.replayed ? " replayed request_id=" + request_id : "");
}

// The caller's deadline on the steady clock, or time_point::max() without one.
std::chrono::steady_clock::time_point SteadyDeadline(const grpc::ServerContext* ctx) {
  const auto left = ctx->deadline() - std::chrono::system_clock::now();
  return left > std::chrono::hours(24 * 365)
             ? std::chrono::steady_clock::time_point::max()
             : std::chrono::steady_clock::now() +
                   std::chrono::duration_cast<std::chrono::steady_clock::duration>(left);
}

// The caller's deadline on the steady clock (queued work it will not wait for is dropped), its
// name and whether it has gone.
Caller CallerOf(const grpc::ServerContext* ctx) {
  Caller caller;
  caller.deadline = SteadyDeadline(ctx);
  caller.client = ClientName(ctx);
  caller.cancelled = [ctx] { return ctx->IsCancelled(); };
  return caller;
}

}  // namespace

RecognizerServiceImpl::RecognizerServiceImpl(const ServerConfig& config, const Encoder& encoder,
                                             const BatchingEncoder* queue, MemoryStore& db,
                                             AccessControl access)
    : config_(config),
      encoder_(encoder),
      recognition_(config, encoder, queue),
      operations_(config, db),
      stream_frames_(config.stream_max, std::size_t{config.stream_frames_mb} << 20),
      access_(std::make_shared<const AccessControl>(std::move(access))) {}

void RecognizerServiceImpl::SetStoreProblem(std::string problem) {
  std::lock_guard lock(store_mu_);
  store_problem_ = std::move(problem);
}

grpc::Status RecognizerServiceImpl::AwaitVersion(const LearnedMemory& memory, std::uint64_t version,
                                                 const grpc::ServerContext* ctx) {
  if (version == 0 || memory.version() >= version) return grpc::Status::OK;
  const auto deadline = std::min(std::chrono::steady_clock::now() + kMaxVersionWait,
                                 SteadyDeadline(ctx) - kVersionAnswerMargin);
  if (memory.WaitForVersion(version, deadline)) return grpc::Status::OK;
  return {grpc::StatusCode::UNAVAILABLE,
          "min_memory_version " + std::to_string(version) +
              " is not applied here yet: this daemon serves memory version " +
              std::to_string(memory.version()) +
              " (GetMemoryInfo.store_problem says whether its store is reachable); retry, or ask a "
              "daemon that has it"};
}

void RecognizerServiceImpl::SetAccess(AccessControl access) {
  auto fresh = std::make_shared<const AccessControl>(std::move(access));
  std::lock_guard lock(access_mu_);
  access_ = std::move(fresh);
}

grpc::Status RecognizerServiceImpl::Allow(const grpc::ServerContext* ctx, Role needed,
                                          const char* method) const {
  std::shared_ptr<const AccessControl> access;
  {
    std::lock_guard lock(access_mu_);
    access = access_;
  }
  return access->Check(ctx, needed, method);
}

// Each RPC runs guarded (rpc_guard.h: logged and counted whatever it returns or throws) and holds
// a pass of the shutdown gate while it runs; once shutdown began it is refused.
template <typename Handler>
grpc::Status RecognizerServiceImpl::Serve(const RpcPolicy& policy, grpc::ServerContext* ctx,
                                          Handler&& handler) {
  std::optional<RequestGate::Pass> pass = gate_.Enter();
  if (!pass) {
    return GuardRpc(policy.method, ctx->peer(), stats_, [](std::string&) { return kShuttingDown; });
  }
  return GuardRpc(policy.method, ctx->peer(), stats_, [&](std::string& detail) -> grpc::Status {
    if (grpc::Status a = Allow(ctx, policy.role, policy.method); !a.ok()) return a;
    if (policy.writes) {
      if (Status w = operations_.CheckWritable(); !w.ok()) return ToGrpc(w);
    }
    Call call;
    call.memory = memory_.load();
    if (policy.needs_memory && !call.memory) return kLoading;
    grpc::Status status = handler(call);
    detail = std::move(call.detail);
    return status;
  });
}

grpc::Status RecognizerServiceImpl::Recognize(grpc::ServerContext* ctx,
                                              const v1::RecognizeRequest* req,
                                              v1::RecognizeResponse* resp) {
  return Serve(rpc::kRecognize, ctx, [&](Call& call) -> grpc::Status {
    if (!req->has_cloud()) return {grpc::StatusCode::INVALID_ARGUMENT, "cloud is missing"};
    if (grpc::Status s = AwaitVersion(*call.memory, req->min_memory_version(), ctx); !s.ok()) {
      return s;
    }
    const CloudSource cloud = [&] { return CloudFromProto(req->cloud()); };
    StatusOr<ObjectAnswer> r =
        recognition_.Recognize(*call.memory, cloud, req->top_k(), CallerOf(ctx), req->track_id());
    if (!r.ok()) return ToGrpc(r.status());
    FillRecognition(*r, resp);
    resp->set_memory_version(r->memory_version);
    const Classification& c = r->classification;
    call.detail =
        "category=" + c.category + " distance=" + std::to_string(c.distance) +
        " points=" + std::to_string(r->points) +
        (r->points_used != r->points ? " cleaned=" + std::to_string(r->points_used) : "") +
        (r->track ? " track=" + r->track->track_id + ":" + r->track->classification.category + "/" +
                        std::to_string(r->track->views)
                  : "");
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerServiceImpl::RecognizeScene(grpc::ServerContext* ctx,
                                                   const v1::RecognizeSceneRequest* req,
                                                   v1::RecognizeSceneResponse* resp) {
  return Serve(rpc::kRecognizeScene, ctx, [&](Call& call) -> grpc::Status {
    if (!req->has_cloud()) return {grpc::StatusCode::INVALID_ARGUMENT, "cloud is missing"};
    StatusOr<SceneOptions> options = SceneOptionsFromProto(req->options(), config_.scene);
    if (!options.ok()) return ToGrpc(options.status());
    if (grpc::Status s = AwaitVersion(*call.memory, req->min_memory_version(), ctx); !s.ok()) {
      return s;
    }
    StatusOr<std::optional<SceneTracking>> tracking = SceneTrackingFromProto(*req);
    if (!tracking.ok()) return ToGrpc(tracking.status());
    const CloudSource cloud = [&] { return CloudFromProto(req->cloud(), /*organized=*/true); };
    StatusOr<SceneAnswer> r =
        recognition_.RecognizeScene(*call.memory, cloud, *options, req->options().top_k(),
                                    CallerOf(ctx), *tracking ? &**tracking : nullptr);
    if (!r.ok()) return ToGrpc(r.status());
    FillScene(*r, req->options().return_indices(), resp);
    if (!req->stream_id().empty() && stream_frames_.enabled()) {
      // Kept with the indices a watcher draws the objects by: the answer itself when it has them.
      v1::RecognizeSceneResponse with_indices;
      if (!req->options().return_indices()) FillScene(*r, /*return_indices=*/true, &with_indices);
      stream_frames_.Put(req->stream_id(), req->cloud(),
                         req->options().return_indices() ? *resp : with_indices);
    }
    std::string labels;
    for (const SceneAnswer::Object& o : r->objects) {
      labels += (labels.empty() ? "" : ",") + o.recognized.classification.category +
                (o.recognized.track ? "@" + o.recognized.track->track_id : "");
    }
    call.detail = "objects=" + std::to_string(r->objects.size()) + " [" + labels +
                  "] points=" + std::to_string(r->scene_points);
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerServiceImpl::GetStreamFrame(grpc::ServerContext* ctx,
                                                   const v1::GetStreamFrameRequest* req,
                                                   v1::GetStreamFrameResponse* resp) {
  return Serve(rpc::kGetStreamFrame, ctx, [&](Call& call) -> grpc::Status {
    if (req->stream_id().empty())
      return {grpc::StatusCode::INVALID_ARGUMENT, "stream_id is missing"};
    std::shared_ptr<const StreamFrames::Frame> frame = stream_frames_.Get(req->stream_id());
    if (!frame) return ToGrpc(NoStreamFrame(req->stream_id(), stream_frames_));
    resp->set_stream_id(req->stream_id());
    resp->set_frame(frame->number);
    resp->set_received_ms(frame->received_ms);
    resp->set_unchanged(req->after_frame() == frame->number);
    if (!resp->unchanged()) {
      *resp->mutable_cloud() = frame->cloud;
      *resp->mutable_scene() = frame->scene;
    }
    call.detail = "stream=" + req->stream_id() + " frame=" + std::to_string(frame->number);
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerServiceImpl::Teach(grpc::ServerContext* ctx, const v1::TeachRequest* req,
                                          v1::TeachResponse* resp) {
  return Serve(rpc::kTeach, ctx, [&](Call& call) -> grpc::Status {
    std::vector<CloudSource> views;
    views.reserve(static_cast<std::size_t>(req->views_size()));
    for (const v1::PointCloud& view : req->views()) {
      views.push_back([&view] { return CloudFromProto(view); });
    }
    const std::vector<std::string> view_ids(req->view_ids().begin(), req->view_ids().end());
    StatusOr<InsertResult> r =
        recognition_.Teach(*call.memory, req->category(), views, req->request_id(), CallerOf(ctx),
                           req->camera_views(), view_ids, req->track_id(), req->object());
    if (!r.ok()) return ToGrpc(r.status());
    FillStored(*r, resp);
    call.detail = StoredDetail(*r, req->request_id());
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerServiceImpl::Correct(grpc::ServerContext* ctx, const v1::CorrectRequest* req,
                                            v1::CorrectResponse* resp) {
  return Serve(rpc::kCorrect, ctx, [&](Call& call) -> grpc::Status {
    const bool has_cloud =
        req->has_cloud() && (req->cloud().xyz_size() > 0 || !req->cloud().pcd().empty());
    const CloudSource cloud = [&] { return CloudFromProto(req->cloud()); };
    StatusOr<InsertResult> r = recognition_.Correct(*call.memory, req->category(), req->view_id(),
                                                    has_cloud ? &cloud : nullptr, req->request_id(),
                                                    CallerOf(ctx), req->track_id());
    if (!r.ok()) return ToGrpc(r.status());
    FillStored(*r, resp);
    call.detail = StoredDetail(*r, req->request_id());
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerServiceImpl::ListCategories(grpc::ServerContext* ctx,
                                                   const v1::ListCategoriesRequest*,
                                                   v1::ListCategoriesResponse* resp) {
  return Serve(rpc::kListCategories, ctx, [&](Call& call) -> grpc::Status {
    StatusOr<std::vector<CategoryRecord>> cats = operations_.ListCategories();
    if (!cats.ok()) return ToGrpc(cats.status());
    for (const CategoryRecord& c : *cats) FillCategoryInfo(c, resp->add_categories());
    call.detail = "categories=" + std::to_string(cats->size());
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerServiceImpl::GetMemoryInfo(grpc::ServerContext* ctx,
                                                  const v1::GetMemoryInfoRequest*,
                                                  v1::GetMemoryInfoResponse* resp) {
  return Serve(rpc::kGetMemoryInfo, ctx, [&](Call& call) -> grpc::Status {
    std::string problem;
    {
      std::lock_guard lock(store_mu_);
      problem = store_problem_;
    }
    FillMemoryInfo({.config = config_,
                    .encoder = encoder_,
                    .recognition = recognition_,
                    .memory = *call.memory,
                    .store = operations_.Facts(),
                    .backup_dir = operations_.backup_dir(),
                    .store_problem = std::move(problem)},
                   resp);
    const auto [streams, bytes] = stream_frames_.Usage();
    resp->set_stream_frames(static_cast<std::uint32_t>(streams));
    resp->set_stream_frames_bytes(bytes);
    resp->set_stream_frames_max_bytes(stream_frames_.max_bytes());
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerServiceImpl::GetCategory(grpc::ServerContext* ctx,
                                                const v1::GetCategoryRequest* req,
                                                v1::GetCategoryResponse* resp) {
  return Serve(rpc::kGetCategory, ctx, [&](Call& call) -> grpc::Status {
    auto r = operations_.GetCategory(req->category());
    if (!r.ok()) return ToGrpc(r.status());
    FillCategoryInfo(r->first, resp->mutable_category());
    for (const ViewRecord& v : r->second) FillViewInfo(v, resp->add_views());
    call.detail = "category=" + req->category() + " views=" + std::to_string(r->second.size());
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerServiceImpl::GetViewImages(grpc::ServerContext* ctx,
                                                  const v1::GetViewImagesRequest* req,
                                                  v1::GetViewImagesResponse* resp) {
  return Serve(rpc::kGetViewImages, ctx, [&](Call& call) -> grpc::Status {
    if (req->view_id() == 0) return kNoViewId;
    StatusOr<StoredViewImages> drawn = operations_.RenderStoredView(req->view_id());
    if (!drawn.ok()) return ToGrpc(drawn.status());
    if (Status s = FillViewImages(req->view_id(), *drawn, resp); !s.ok()) return ToGrpc(s);
    call.detail = "view=" + std::to_string(req->view_id()) + " category=" + drawn->category;
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerServiceImpl::ForgetCategory(grpc::ServerContext* ctx,
                                                   const v1::ForgetCategoryRequest* req,
                                                   v1::ForgetCategoryResponse* resp) {
  return Serve(rpc::kForgetCategory, ctx, [&](Call& call) -> grpc::Status {
    if (Status s = CheckExistingLabel(req->category()); !s.ok()) return ToGrpc(s);
    StatusOr<ForgottenCategory> removed = call.memory->ForgetCategory(req->category());
    if (!removed.ok()) return ToGrpc(removed.status());
    resp->set_category(req->category());
    resp->set_removed_views(removed->views);
    resp->set_memory_version(removed->version);
    call.detail = "category=" + req->category() +
                  " removed_views=" + std::to_string(removed->views) + " client=" + ClientName(ctx);
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerServiceImpl::DeleteView(grpc::ServerContext* ctx,
                                               const v1::DeleteViewRequest* req,
                                               v1::DeleteViewResponse* resp) {
  return Serve(rpc::kDeleteView, ctx, [&](Call& call) -> grpc::Status {
    if (req->view_id() == 0) return kNoViewId;
    StatusOr<DeletedView> r = call.memory->DeleteView(req->view_id());
    if (!r.ok()) return ToGrpc(r.status());
    resp->set_view_id(req->view_id());
    resp->set_category(r->category);
    resp->set_category_views(r->category_views);
    resp->set_category_removed(r->category_views == 0);
    resp->set_memory_version(r->version);
    call.detail = "view=" + std::to_string(req->view_id()) + " category=" + r->category +
                  " client=" + ClientName(ctx);
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerServiceImpl::RenameCategory(grpc::ServerContext* ctx,
                                                   const v1::RenameCategoryRequest* req,
                                                   v1::RenameCategoryResponse* resp) {
  return Serve(rpc::kRenameCategory, ctx, [&](Call& call) -> grpc::Status {
    if (Status s = CheckExistingLabel(req->category()); !s.ok()) return ToGrpc(s);
    if (Status s = ValidateCategoryLabel(req->new_name()); !s.ok()) {
      return ToGrpc(InvalidArgument("new_name: " + s.message()));
    }
    StatusOr<RenameResult> r = call.memory->RenameCategory(req->category(), req->new_name());
    if (!r.ok()) return ToGrpc(r.status());
    resp->set_category(req->new_name());
    resp->set_merged(r->merged);
    resp->set_moved_views(r->moved_views);
    resp->set_category_views(r->category_views);
    resp->set_memory_version(r->version);
    call.detail = "category=" + req->category() + " new_name=" + req->new_name() +
                  (r->merged ? " merged" : "") + " client=" + ClientName(ctx);
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerServiceImpl::Backup(grpc::ServerContext* ctx, const v1::BackupRequest* req,
                                           v1::BackupResponse* resp) {
  return Serve(rpc::kBackup, ctx, [&](Call& call) -> grpc::Status {
    StatusOr<BackupWritten> r = operations_.Backup(req->file_name());
    if (!r.ok()) return ToGrpc(r.status());
    resp->set_path(r->path);
    resp->set_bytes(r->bytes);
    resp->set_seconds(r->seconds);
    call.detail =
        "path=" + r->path + " bytes=" + std::to_string(r->bytes) + " client=" + ClientName(ctx);
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerServiceImpl::TrainClassifier(grpc::ServerContext* ctx,
                                                    const v1::TrainClassifierRequest* req,
                                                    v1::TrainClassifierResponse* resp) {
  return Serve(rpc::kTrainClassifier, ctx, [&](Call& call) -> grpc::Status {
    ClassifierTrainingRequest request = TrainingRequestFromProto(*req);
    request.deadline = SteadyDeadline(ctx);
    request.cancelled = [ctx] { return ctx->IsCancelled(); };
    StatusOr<HeadTraining> training = operations_.TrainClassifier(*call.memory, request);
    if (!training.ok()) return ToGrpc(training.status());
    FillClassifierInfo(config_.classifier, call.memory->head(), resp->mutable_info());
    call.detail = "epochs=" + std::to_string(training->network.epochs) +
                  " frames=" + (training->all_frames ? "all" : "own") +
                  (req->wait() ? " waited" : "") + " client=" + ClientName(ctx);
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerServiceImpl::GetClassifierInfo(grpc::ServerContext* ctx,
                                                      const v1::GetClassifierInfoRequest*,
                                                      v1::GetClassifierInfoResponse* resp) {
  return Serve(rpc::kGetClassifierInfo, ctx, [&](Call& call) -> grpc::Status {
    FillClassifierInfo(config_.classifier, call.memory->head(), resp);
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerServiceImpl::GetStats(grpc::ServerContext* ctx, const v1::GetStatsRequest*,
                                             v1::GetStatsResponse* resp) {
  return Serve(rpc::kGetStats, ctx, [&](Call& call) -> grpc::Status {
    FillStats(stats_, call.memory, operations_.StorageBytes(), recognition_.queue(), resp);
    return grpc::Status::OK;
  });
}

void RecognizerServiceImpl::StopAccepting() { gate_.Close(); }

bool RecognizerServiceImpl::WaitForHandlers(std::chrono::steady_clock::time_point deadline) {
  return gate_.WaitIdle(deadline);
}

std::size_t RecognizerServiceImpl::handlers_running() const { return gate_.in_flight(); }

}  // namespace orthonet
