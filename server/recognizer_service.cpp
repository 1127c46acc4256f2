#include "recognizer_service.h"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <optional>

#include "orthonet/core/encoders/batching_encoder.h"
#include "orthonet/core/memory/category_label.h"
#include "orthonet/v1/status_code_name.h"
#include "proto_convert.h"
#include "request_limits.h"
#include "rpc_guard.h"
#include "rpc_log.h"

namespace orthonet {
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

grpc::Status ToGrpc(const Status& s) {
  return s.ok() ? grpc::Status::OK : grpc::Status(ToGrpc(s.code()), s.message());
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

void FillRecognition(const Recognized& r, v1::RecognizeResponse* resp) {
  const Classification& c = r.classification;
  resp->set_category(c.category);
  resp->set_known(c.known);
  resp->set_distance(c.distance);
  resp->set_confidence(c.confidence);
  resp->set_novelty(c.novelty);
  for (const Neighbour& n : c.candidates) {
    v1::Candidate* cand = resp->add_candidates();
    cand->set_category(n.category);
    cand->set_distance(n.distance);
    cand->set_nearest_view(n.view_id);
  }
  FillPose(r.frame, r.frame_id, resp->mutable_pose());
  resp->set_view_id(r.view_id);
  resp->set_decided_by(r.head_decided ? v1::DECIDER_HEAD : v1::DECIDER_MEMORY);
  resp->set_head_probability(r.head_probability);
}

void FillClassifierInfo(const ServerConfig& config, const ClassifierHead& head,
                        v1::GetClassifierInfoResponse* resp) {
  const HeadStatus s = head.status();
  resp->set_mode(ClassifierModeName(config.classifier));
  resp->set_ready(s.ready);
  resp->set_training(s.training);
  resp->set_epoch(static_cast<std::uint32_t>(s.progress.epoch));
  resp->set_epochs(static_cast<std::uint32_t>(s.progress.epochs));
  resp->set_loss(s.progress.loss);
  resp->set_train_accuracy(s.progress.train_accuracy);
  if (s.record) {
    resp->set_trained_views(s.record->views);
    resp->set_trained_last_view_id(s.record->last_view_id);
    resp->set_encoder_fingerprint(s.record->encoder);
    for (const std::string& c : s.record->categories) resp->add_categories(c);
    resp->set_trained_at(s.record->trained_at);
    resp->set_report(s.record->report);
  }
  resp->set_train_seconds(s.train_seconds);
  resp->set_problem(s.problem);
  resp->set_module_path(ClassifierModulePath());
}

void FillCategoryInfo(const CategoryRecord& c, v1::CategoryInfo* info) {
  info->set_name(c.name);
  info->set_views(c.views);
  info->set_taught_views(c.taught_views);
  info->set_corrected_views(c.corrected_views);
  info->set_created_at(c.created_at);
  info->set_updated_at(c.updated_at);
}

// Names of existing categories are not re-validated (a label stored by an older build stays
// reachable); only emptiness is refused.
Status CheckExistingLabel(const std::string& label) {
  if (label.empty()) return InvalidArgument("category is empty; give the category's name");
  return Status::Ok();
}

// The caller's deadline on the steady clock (queued work it will not wait for is dropped), its
// name and whether it has gone.
Caller CallerOf(const grpc::ServerContext* ctx) {
  Caller caller;
  const auto left = ctx->deadline() - std::chrono::system_clock::now();
  caller.deadline = left > std::chrono::hours(24 * 365)
                        ? Encoder::Deadline::max()
                        : std::chrono::steady_clock::now() +
                              std::chrono::duration_cast<std::chrono::steady_clock::duration>(left);
  caller.client = ClientName(ctx);
  caller.cancelled = [ctx] { return ctx->IsCancelled(); };
  return caller;
}

}  // namespace

RecognizerService::RecognizerService(const ServerConfig& config, const Encoder& encoder,
                                     const BatchingEncoder* queue, MemoryStore& db,
                                     AccessControl access)
    : config_(config),
      encoder_(encoder),
      db_(db),
      distance_(config.distance),
      recognition_(config, encoder, queue),
      // A PostgreSQL memory has no folder: Backup needs backup_dir then.
      backup_dir_(!config.backup_dir.empty() ? config.backup_dir
                  : IsPostgresLocation(config.database)
                      ? std::string()
                      : std::filesystem::absolute(config.database).parent_path().string()),
      access_(std::make_shared<const AccessControl>(std::move(access))) {}

void RecognizerService::SetStoreProblem(std::string problem) {
  std::lock_guard lock(store_mu_);
  store_problem_ = std::move(problem);
}

grpc::Status RecognizerService::AwaitVersion(const LearnedMemory& memory, std::uint64_t version,
                                             const grpc::ServerContext* ctx) {
  if (version == 0 || memory.version() >= version) return grpc::Status::OK;
  auto deadline = std::chrono::steady_clock::now() + kMaxVersionWait;
  const auto client = ctx->deadline();
  if (client != std::chrono::system_clock::time_point::max()) {
    deadline =
        std::min(deadline, std::chrono::steady_clock::now() +
                               std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   client - std::chrono::system_clock::now()) -
                               kVersionAnswerMargin);
  }
  if (memory.WaitForVersion(version, deadline)) return grpc::Status::OK;
  return {grpc::StatusCode::UNAVAILABLE,
          "min_memory_version " + std::to_string(version) +
              " is not applied here yet: this daemon serves memory version " +
              std::to_string(memory.version()) +
              " (GetMemoryInfo.store_problem says whether its store is reachable); retry, or ask a "
              "daemon that has it"};
}

void RecognizerService::SetAccess(AccessControl access) {
  auto fresh = std::make_shared<const AccessControl>(std::move(access));
  std::lock_guard lock(access_mu_);
  access_ = std::move(fresh);
}

grpc::Status RecognizerService::Allow(const grpc::ServerContext* ctx, Role needed,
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
grpc::Status RecognizerService::Serve(const RpcPolicy& policy, grpc::ServerContext* ctx,
                                      Handler&& handler) {
  std::optional<RequestGate::Pass> pass = gate_.Enter();
  if (!pass) {
    log::Rpc(policy.method, ctx->peer(), "UNAVAILABLE", 0.0, kShuttingDown.error_message());
    stats_.Record(policy.method, "UNAVAILABLE", 0.0);
    return kShuttingDown;
  }
  return GuardRpc(policy.method, ctx->peer(), stats_, [&](std::string& detail) -> grpc::Status {
    if (grpc::Status a = Allow(ctx, policy.role, policy.method); !a.ok()) return a;
    if (policy.writes) {
      if (Status w = db_.CheckWritable(); !w.ok()) return ToGrpc(w);
    }
    Call call;
    call.memory = memory_.load();
    if (policy.needs_memory && !call.memory) return kLoading;
    grpc::Status status = handler(call);
    detail = std::move(call.detail);
    return status;
  });
}

template <typename Response>
void RecognizerService::FillStored(const InsertResult& r, const std::string& request_id,
                                   Response* resp, std::string* detail) {
  resp->set_category(r.category);
  resp->set_created(r.created);
  resp->set_stored_views(static_cast<std::uint32_t>(r.view_ids.size()));
  resp->set_category_views(r.category_views);
  for (std::uint64_t id : r.view_ids) resp->add_view_ids(id);
  resp->set_memory_version(r.version);
  *detail = "category=" + r.category + " views=" + std::to_string(r.view_ids.size()) +
            (r.replayed ? " replayed request_id=" + request_id : "");
}

grpc::Status RecognizerService::Recognize(grpc::ServerContext* ctx, const v1::RecognizeRequest* req,
                                          v1::RecognizeResponse* resp) {
  return Serve(rpc::kRecognize, ctx, [&](Call& call) -> grpc::Status {
    if (!req->has_cloud()) return {grpc::StatusCode::INVALID_ARGUMENT, "cloud is missing"};
    if (grpc::Status s = AwaitVersion(*call.memory, req->min_memory_version(), ctx); !s.ok()) {
      return s;
    }
    const CloudSource cloud = [&] { return CloudFromProto(req->cloud()); };
    StatusOr<Recognized> r =
        recognition_.Recognize(*call.memory, cloud, req->top_k(), CallerOf(ctx));
    if (!r.ok()) return ToGrpc(r.status());
    FillRecognition(*r, resp);
    resp->set_memory_version(r->memory_version);
    const Classification& c = r->classification;
    call.detail = "category=" + c.category + " distance=" + std::to_string(c.distance) +
                  " points=" + std::to_string(r->points) +
                  (r->points_used != r->points ? " cleaned=" + std::to_string(r->points_used) : "");
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerService::RecognizeScene(grpc::ServerContext* ctx,
                                               const v1::RecognizeSceneRequest* req,
                                               v1::RecognizeSceneResponse* resp) {
  return Serve(rpc::kRecognizeScene, ctx, [&](Call& call) -> grpc::Status {
    if (!req->has_cloud()) return {grpc::StatusCode::INVALID_ARGUMENT, "cloud is missing"};
    StatusOr<SceneOptions> options = SceneOptionsFromProto(req->options(), config_.scene);
    if (!options.ok()) return ToGrpc(options.status());
    if (grpc::Status s = AwaitVersion(*call.memory, req->min_memory_version(), ctx); !s.ok()) {
      return s;
    }
    const CloudSource cloud = [&] { return CloudFromProto(req->cloud(), /*organized=*/true); };
    StatusOr<RecognizedScene> r = recognition_.RecognizeScene(
        *call.memory, cloud, *options, req->options().top_k(), CallerOf(ctx));
    if (!r.ok()) return ToGrpc(r.status());
    const SceneSegmentation& s = r->segmentation;
    FillPlane(s.plane.coefficients, resp->mutable_plane());
    resp->set_plane_inliers(s.plane.inliers);
    resp->set_plane_given(s.plane.given);
    std::string labels;
    for (const RecognizedScene::Object& o : r->objects) {
      v1::SceneObject* out = resp->add_objects();
      FillRecognition(o.recognized, out->mutable_recognition());
      out->set_points(static_cast<std::uint32_t>(o.indices.size()));
      if (req->options().return_indices()) {
        out->mutable_indices()->Add(o.indices.begin(), o.indices.end());
      }
      labels += (labels.empty() ? "" : ",") + o.recognized.classification.category;
    }
    resp->set_diagnosis(s.diagnosis);
    resp->set_memory_version(r->memory_version);
    resp->set_scene_points(r->scene_points);
    resp->set_finite_points(s.finite_points);
    resp->set_above_points(s.above_points);
    resp->set_too_small(static_cast<std::uint32_t>(s.too_small));
    resp->set_too_large(static_cast<std::uint32_t>(s.too_large));
    resp->set_beyond_max(static_cast<std::uint32_t>(s.beyond_max));
    resp->set_refused(static_cast<std::uint32_t>(r->refused));
    resp->set_organized(s.organized);
    v1::SceneTimings* t = resp->mutable_timings();
    t->set_decode_ms(r->decode_ms);
    t->set_filter_ms(s.timings.filter_ms);
    t->set_plane_ms(s.timings.plane_ms);
    t->set_above_ms(s.timings.above_ms);
    t->set_cluster_ms(s.timings.cluster_ms);
    t->set_prepare_ms(r->prepare_ms);
    t->set_encode_ms(r->encode_ms);
    t->set_classify_ms(r->classify_ms);
    call.detail = "objects=" + std::to_string(r->objects.size()) + " [" + labels +
                  "] points=" + std::to_string(r->scene_points);
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerService::Teach(grpc::ServerContext* ctx, const v1::TeachRequest* req,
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
                           req->camera_views(), view_ids);
    if (!r.ok()) return ToGrpc(r.status());
    FillStored(*r, req->request_id(), resp, &call.detail);
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerService::Correct(grpc::ServerContext* ctx, const v1::CorrectRequest* req,
                                        v1::CorrectResponse* resp) {
  return Serve(rpc::kCorrect, ctx, [&](Call& call) -> grpc::Status {
    const bool has_cloud =
        req->has_cloud() && (req->cloud().xyz_size() > 0 || !req->cloud().pcd().empty());
    const CloudSource cloud = [&] { return CloudFromProto(req->cloud()); };
    StatusOr<InsertResult> r =
        recognition_.Correct(*call.memory, req->category(), req->view_id(),
                             has_cloud ? &cloud : nullptr, req->request_id(), CallerOf(ctx));
    if (!r.ok()) return ToGrpc(r.status());
    FillStored(*r, req->request_id(), resp, &call.detail);
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerService::ListCategories(grpc::ServerContext* ctx,
                                               const v1::ListCategoriesRequest*,
                                               v1::ListCategoriesResponse* resp) {
  return Serve(rpc::kListCategories, ctx, [&](Call& call) -> grpc::Status {
    StatusOr<std::vector<CategoryRecord>> cats = db_.ListCategories();
    if (!cats.ok()) return ToGrpc(cats.status());
    for (const CategoryRecord& c : *cats) FillCategoryInfo(c, resp->add_categories());
    call.detail = "categories=" + std::to_string(cats->size());
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerService::GetMemoryInfo(grpc::ServerContext* ctx,
                                              const v1::GetMemoryInfoRequest*,
                                              v1::GetMemoryInfoResponse* resp) {
  return Serve(rpc::kGetMemoryInfo, ctx, [&](Call& call) -> grpc::Status {
    const MemoryCounts counts = call.memory->Counts();
    resp->set_categories(counts.categories);
    resp->set_views(counts.views);
    resp->set_encoder(encoder_.name());
    resp->set_encoder_fingerprint(call.memory->fingerprint());
    resp->set_stored_frames(StoredFramesName(call.memory->frames()));
    resp->set_descriptor_size(static_cast<std::uint32_t>(encoder_.dimension()));
    resp->set_distance(DistanceName(distance_));
    resp->set_unknown_distance(recognition_.unknown_distance());
    resp->set_novelty_threshold(call.memory->novelty_threshold());
    resp->set_scene_max_points(config_.scene.max_points);
    resp->set_schema_version(static_cast<std::uint32_t>(db_.schema_version()));
    resp->set_database_path(db_.path());
    resp->set_database_bytes(db_.StorageBytes());
    resp->set_min_points(static_cast<std::uint32_t>(config_.limits.min_points));
    resp->set_max_points(static_cast<std::uint32_t>(config_.limits.max_points));
    resp->set_max_views_per_request(config_.max_views_per_request);
    resp->set_recent_views_capacity(config_.recent_views);
    resp->set_recent_views_ttl_seconds(config_.recent_views_ttl_seconds);
    resp->set_version(ORTHONET_VERSION);
    resp->set_neighbours(static_cast<std::uint32_t>(recognition_.rule().neighbours));
    resp->set_vote_rule(VoteRuleName(recognition_.rule().vote));
    resp->set_backup_dir(backup_dir_);
    resp->set_memory_precision(PrecisionName(call.memory->search_options().precision));
    resp->set_descriptor_ram_bytes(counts.views * call.memory->descriptor_bytes_per_view());
    resp->set_search_threads(static_cast<std::uint32_t>(call.memory->search_options().threads));
    resp->set_read_only(db_.read_only());
    resp->set_search_index(SearchIndexName(call.memory->search_options().index));
    resp->set_index_lists(static_cast<std::uint32_t>(call.memory->index_lists()));
    resp->set_index_probe(static_cast<std::uint32_t>(call.memory->search_options().index_probe));
    resp->set_memory_version(call.memory->version());
    resp->set_database_backend(IsPostgresLocation(config_.database) ? "postgresql" : "sqlite");
    {
      std::lock_guard lock(store_mu_);
      resp->set_store_problem(store_problem_);
    }
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerService::GetCategory(grpc::ServerContext* ctx,
                                            const v1::GetCategoryRequest* req,
                                            v1::GetCategoryResponse* resp) {
  return Serve(rpc::kGetCategory, ctx, [&](Call& call) -> grpc::Status {
    if (Status s = CheckExistingLabel(req->category()); !s.ok()) return ToGrpc(s);
    auto r = db_.GetCategory(req->category());
    if (!r.ok()) return ToGrpc(r.status());
    FillCategoryInfo(r->first, resp->mutable_category());
    for (const ViewRecord& v : r->second) {
      v1::ViewInfo* info = resp->add_views();
      info->set_id(v.id);
      info->set_source(ViewSourceName(v.source));
      info->set_points(v.points);
      info->set_frame_id(v.frame_id);
      info->set_client(v.client);
      info->set_request_id(v.request_id);
      info->set_created_at(v.created_at);
      info->set_encoder_fingerprint(v.encoder);
    }
    call.detail = "category=" + req->category() + " views=" + std::to_string(r->second.size());
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerService::ForgetCategory(grpc::ServerContext* ctx,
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

grpc::Status RecognizerService::DeleteView(grpc::ServerContext* ctx,
                                           const v1::DeleteViewRequest* req,
                                           v1::DeleteViewResponse* resp) {
  return Serve(rpc::kDeleteView, ctx, [&](Call& call) -> grpc::Status {
    if (req->view_id() == 0) {
      return {grpc::StatusCode::INVALID_ARGUMENT,
              "view_id is missing; GetCategory lists a category's view ids"};
    }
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

grpc::Status RecognizerService::RenameCategory(grpc::ServerContext* ctx,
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

grpc::Status RecognizerService::Backup(grpc::ServerContext* ctx, const v1::BackupRequest* req,
                                       v1::BackupResponse* resp) {
  return Serve(rpc::kBackup, ctx, [&](Call& call) -> grpc::Status {
    std::string name = req->file_name();
    if (name.empty()) {
      char stamp[32];
      const std::time_t now = std::time(nullptr);
      std::tm utc{};
      gmtime_r(&now, &utc);
      std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &utc);
      name = std::string("orthonet-backup-") + stamp + ".db";
    }
    const bool valid = name.size() <= kMaxNameLength && name[0] != '.' &&
                       name.find_first_not_of(
                           "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                           "0123456789._-") == std::string::npos;
    if (!valid) {
      return {grpc::StatusCode::INVALID_ARGUMENT,
              "file_name '" + name +
                  "' must be a plain file name: letters, digits and ._- only, no folders, "
                  "not starting with '.', at most " +
                  kMaxNameLengthText + " characters"};
    }
    if (backup_dir_.empty()) {
      return {grpc::StatusCode::FAILED_PRECONDITION,
              "this memory lives in PostgreSQL, which has no folder to write a backup beside: set "
              "backup_dir in orthonetd's configuration (or use pg_dump on the database)"};
    }
    const std::string path = (std::filesystem::path(backup_dir_) / name).string();
    const auto t0 = std::chrono::steady_clock::now();
    StatusOr<std::uint64_t> bytes = db_.Backup(path);
    if (!bytes.ok()) return ToGrpc(bytes.status());
    resp->set_path(path);
    resp->set_bytes(*bytes);
    resp->set_seconds(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    call.detail =
        "path=" + path + " bytes=" + std::to_string(*bytes) + " client=" + ClientName(ctx);
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerService::TrainClassifier(grpc::ServerContext* ctx,
                                                const v1::TrainClassifierRequest* req,
                                                v1::TrainClassifierResponse* resp) {
  return Serve(rpc::kTrainClassifier, ctx, [&](Call& call) -> grpc::Status {
    HeadTraining training = DefaultHeadTraining();
    if (req->linear() && req->hidden_layers_size() > 0) {
      return {grpc::StatusCode::INVALID_ARGUMENT,
              "linear and hidden_layers exclude each other: a linear softmax has no hidden layer"};
    }
    if (req->linear()) training.network.hidden.clear();
    if (req->hidden_layers_size() > 0) {
      training.network.hidden.assign(req->hidden_layers().begin(), req->hidden_layers().end());
    }
    if (req->epochs() > 0) training.network.epochs = req->epochs();
    if (req->learning_rate() != 0) training.network.learning_rate = req->learning_rate();
    if (req->seed() != 0) training.network.seed = req->seed();
    if (!req->frames().empty() && req->frames() != "own" && req->frames() != "all") {
      return {grpc::StatusCode::INVALID_ARGUMENT,
              "frames is \"" + req->frames() +
                  "\": own (each view's own frame), all (every frame it is stored under) or "
                  "empty (all with frame_up and several stored frames, else own)"};
    }
    ClassifierHead& head = call.memory->head();
    // Upright frames' quarter turns are the one axis a frame cannot settle: trained on all of
    // them, the head stops depending on it (chosen on validation, trained_classifier.md).
    training.all_frames = req->frames().empty()
                              ? config_.frame.up.has_value() && head.frames_per_view() > 1
                              : req->frames() == "all";
    if (training.all_frames && req->epochs() == 0) {
      training.network.epochs =
          std::max<std::size_t>(1, training.network.epochs / head.frames_per_view());
    }
    if (Status s = head.StartTraining(training); !s.ok()) return ToGrpc(s);
    if (req->wait()) {
      // Until the caller's deadline (the server's clock), or for good without one.
      const auto left = ctx->deadline() - std::chrono::system_clock::now();
      const auto until = ctx->deadline() == std::chrono::system_clock::time_point::max()
                             ? std::chrono::steady_clock::time_point::max()
                             : std::chrono::steady_clock::now() + left;
      while (!head.WaitForTraining(
          std::min(until, std::chrono::steady_clock::now() + std::chrono::milliseconds(200)))) {
        if (ctx->IsCancelled() || std::chrono::steady_clock::now() >= until) {
          return {grpc::StatusCode::DEADLINE_EXCEEDED,
                  "the training goes on in the background; follow it with GetClassifierInfo"};
        }
      }
    }
    FillClassifierInfo(config_, head, resp->mutable_info());
    call.detail = "epochs=" + std::to_string(training.network.epochs) +
                  " frames=" + (training.all_frames ? "all" : "own") +
                  (req->wait() ? " waited" : "") + " client=" + ClientName(ctx);
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerService::GetClassifierInfo(grpc::ServerContext* ctx,
                                                  const v1::GetClassifierInfoRequest*,
                                                  v1::GetClassifierInfoResponse* resp) {
  return Serve(rpc::kGetClassifierInfo, ctx, [&](Call& call) -> grpc::Status {
    FillClassifierInfo(config_, call.memory->head(), resp);
    return grpc::Status::OK;
  });
}

grpc::Status RecognizerService::GetStats(grpc::ServerContext* ctx, const v1::GetStatsRequest*,
                                         v1::GetStatsResponse* resp) {
  return Serve(rpc::kGetStats, ctx, [&](Call& call) -> grpc::Status {
    resp->set_uptime_seconds(stats_.uptime_seconds());
    for (const MethodStats& m : stats_.Snapshot()) {
      v1::MethodStats* out = resp->add_methods();
      out->set_method(m.method);
      out->set_calls(m.calls);
      out->set_errors(m.errors);
      for (const auto& [code, n] : m.status_codes) (*out->mutable_status_codes())[code] = n;
      out->set_latency_ms_mean(m.mean_ms);
      out->set_latency_ms_p50(m.p50_ms);
      out->set_latency_ms_p90(m.p90_ms);
      out->set_latency_ms_p99(m.p99_ms);
      out->set_latency_ms_max(m.max_ms);
    }
    if (LearnedMemory* memory = call.memory) {
      const MemoryCounts counts = memory->Counts();
      resp->set_categories(counts.categories);
      resp->set_views(counts.views);
    }
    resp->set_database_bytes(db_.StorageBytes());
    if (const BatchingEncoder* queue = recognition_.queue()) {
      const BatchingCounters c = queue->counters();
      v1::EncoderQueueStats* q = resp->mutable_encoder_queue();
      q->set_batches(c.batches);
      q->set_objects(c.objects);
      q->set_rejected_objects(c.rejected);
      q->set_expired_objects(c.expired);
      q->set_largest_batch(c.largest_batch);
      q->set_queued_objects(c.queued);
      q->set_max_batch_objects(queue->options().max_batch_objects);
      q->set_max_queued_objects(queue->options().max_queued_objects);
      q->set_busy_microseconds(c.busy_us);
    }
    return grpc::Status::OK;
  });
}

void RecognizerService::StopAccepting() { gate_.Close(); }

bool RecognizerService::WaitForHandlers(std::chrono::steady_clock::time_point deadline) {
  return gate_.WaitIdle(deadline);
}

std::size_t RecognizerService::handlers_running() const { return gate_.in_flight(); }

}  // namespace orthonet
