#include "recognizer_service.h"

#include <chrono>
#include <ctime>
#include <filesystem>
#include <optional>

#include "orthonet/core/batching_encoder.h"
#include "orthonet/core/category_label.h"
#include "orthonet/v1/status_code_name.h"
#include "proto_convert.h"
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
  }
  return grpc::StatusCode::UNKNOWN;
}

grpc::Status ToGrpc(const Status& s) {
  return s.ok() ? grpc::Status::OK : grpc::Status(ToGrpc(s.code()), s.message());
}

// Logs the RPC when it goes out of scope, with whatever status the handler returned.
class RpcScope {
 public:
  RpcScope(const char* method, grpc::ServerContext* ctx, RpcStats& stats)
      : method_(method), ctx_(ctx), stats_(stats), start_(std::chrono::steady_clock::now()) {}
  grpc::Status Done(grpc::Status status) {
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_)
            .count();
    const char* code = v1::StatusCodeName(status.error_code());
    log::Rpc(method_, ctx_->peer(), code, ms, status.ok() ? detail : status.error_message());
    stats_.Record(method_, code, ms);
    return status;
  }
  std::string detail;

 private:
  const char* method_;
  grpc::ServerContext* ctx_;
  RpcStats& stats_;
  std::chrono::steady_clock::time_point start_;
};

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
    return std::string(it->second.data(), std::min<std::size_t>(it->second.size(), 128));
  return ctx->peer();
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

Status CheckRequestId(const std::string& id) {
  if (id.size() > 128) return InvalidArgument("request_id is longer than 128 characters");
  return Status::Ok();
}

// config's neighbours and vote_rule; "auto" (unset) takes the encoder's.
NeighbourRule ResolveNeighbourRule(const ServerConfig& config, const Encoder& encoder) {
  NeighbourRule rule = encoder.default_neighbour_rule();
  if (config.neighbours) rule.neighbours = *config.neighbours;
  if (config.vote_rule) rule.vote = *config.vote_rule;
  return rule;
}

}  // namespace

RecognizerService::RecognizerService(const ServerConfig& config, const Encoder& encoder,
                                     MemoryStore& db, AccessControl access)
    : config_(config),
      encoder_(encoder),
      queue_(dynamic_cast<const BatchingEncoder*>(&encoder)),
      db_(db),
      distance_(ParseDistance(config.distance).value_or(DistanceKind::kChiSquared)),
      unknown_distance_(config.unknown_distance.value_or(encoder.default_unknown_distance())),
      rule_(ResolveNeighbourRule(config, encoder)),
      recent_(config.recent_views, std::chrono::seconds(config.recent_views_ttl_seconds)),
      backup_dir_(!config.backup_dir.empty()
                      ? config.backup_dir
                      : std::filesystem::absolute(config.database).parent_path().string()),
      access_(std::make_shared<const AccessControl>(std::move(access))) {}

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

StatusOr<PreparedObject> RecognizerService::PrepareCloud(const v1::PointCloud& msg) const {
  StatusOr<PointCloud> cloud = CloudFromProto(msg);
  if (!cloud.ok()) return cloud.status();
  return PrepareObject(std::move(cloud).value(), config_.limits);
}

std::shared_ptr<NewView> RecognizerService::MakeView(const PreparedObject& object,
                                                     Descriptor descriptor) {
  auto view = std::make_shared<NewView>();
  view->descriptor = std::move(descriptor);
  view->xyz = CloudToXyz(object.cloud);
  for (const auto& c : object.cloud.rgb) view->rgb.insert(view->rgb.end(), c.begin(), c.end());
  view->frame_id = object.cloud.frame_id;
  return view;
}

Status RecognizerService::RoomInQueue(std::size_t objects) const {
  return queue_ ? queue_->CheckRoom(objects) : Status::Ok();
}

StatusOr<std::vector<Descriptor>> RecognizerService::EncodeForCaller(
    const grpc::ServerContext* ctx, BatchingEncoder::Arrival& arrival,
    std::span<const PreparedObject* const> objects) const {
  // The caller's deadline on the steady clock, so queued work it will not wait for is dropped.
  const auto left = ctx->deadline() - std::chrono::system_clock::now();
  const Encoder::Deadline deadline =
      left > std::chrono::hours(24 * 365)
          ? Encoder::Deadline::max()
          : std::chrono::steady_clock::now() +
                std::chrono::duration_cast<std::chrono::steady_clock::duration>(left);
  if (queue_) return queue_->Submit(objects, deadline, &arrival);
  return encoder_.EncodeBatchBefore(objects, deadline);
}

StatusOr<std::vector<Descriptor>> RecognizerService::EncodeToStore(
    const grpc::ServerContext* ctx, BatchingEncoder::Arrival& arrival,
    std::span<const PreparedObject* const> objects, StoredFrames frames,
    std::span<const Descriptor* const> own) const {
  return EncodeForMemory(
      objects, frames,
      [&](std::span<const PreparedObject* const> all) {
        return EncodeForCaller(ctx, arrival, all);
      },
      own);
}

StatusOr<RecognizerService::Encoded> RecognizerService::EncodeCloud(
    const grpc::ServerContext* ctx, BatchingEncoder::Arrival& arrival,
    const v1::PointCloud& msg) const {
  StatusOr<PreparedObject> object = PrepareCloud(msg);
  if (!object.ok()) return object.status();
  const PreparedObject* one[] = {&*object};
  StatusOr<std::vector<Descriptor>> descriptor = EncodeForCaller(ctx, arrival, one);
  if (!descriptor.ok()) return descriptor.status();
  auto view = MakeView(*object, std::move(descriptor->front()));
  return Encoded{std::move(object).value(), std::move(view)};
}

grpc::Status RecognizerService::RecognizeImpl(grpc::ServerContext* ctx,
                                              const v1::RecognizeRequest* req,
                                              v1::RecognizeResponse* resp) {
  RpcScope rpc("Recognize", ctx, stats_);
  if (grpc::Status a = Allow(ctx, Role::kRecognize, "Recognize"); !a.ok()) return rpc.Done(a);
  LearnedMemory* memory = memory_.load();
  if (!memory) return rpc.Done(kLoading);
  if (!req->has_cloud()) return rpc.Done({grpc::StatusCode::INVALID_ARGUMENT, "cloud is missing"});
  if (Status room = RoomInQueue(1); !room.ok()) return rpc.Done(ToGrpc(room));
  BatchingEncoder::Arrival arrival(queue_);
  StatusOr<Encoded> enc = EncodeCloud(ctx, arrival, req->cloud());
  if (!enc.ok()) return rpc.Done(ToGrpc(enc.status()));

  const std::size_t top_k = req->top_k() == 0 ? 3 : req->top_k();
  const Classification c = memory->Classify(enc->view->descriptor, top_k, unknown_distance_,
                                            rule_.neighbours, rule_.vote);
  resp->set_category(c.category);
  resp->set_known(c.known);
  resp->set_distance(c.distance);
  resp->set_confidence(c.confidence);
  for (const Neighbour& n : c.candidates) {
    v1::Candidate* cand = resp->add_candidates();
    cand->set_category(n.category);
    cand->set_distance(n.distance);
    cand->set_nearest_view(n.view_id);
  }
  FillPose(enc->object.frame, enc->object.cloud.frame_id, resp->mutable_pose());
  resp->set_view_id(recent_.Put(enc->view));
  rpc.detail = "category=" + c.category + " distance=" + std::to_string(c.distance) +
               " points=" + std::to_string(enc->object.cloud.size());
  return rpc.Done(grpc::Status::OK);
}

template <typename Response>
grpc::Status RecognizerService::StoreViews(grpc::ServerContext* ctx, const std::string& category,
                                           ViewSource source, std::vector<NewView> views,
                                           const std::string& request_id, Response* resp,
                                           std::string* detail) {
  // A request whose deadline has passed is not applied: the caller has stopped waiting.
  if (ctx->IsCancelled() || ctx->deadline() < std::chrono::system_clock::now()) {
    return {grpc::StatusCode::DEADLINE_EXCEEDED, "deadline passed before the views were stored"};
  }
  StatusOr<InsertResult> r =
      memory_.load()->Store(category, source, views, ClientName(ctx), request_id);
  if (!r.ok()) return ToGrpc(r.status());
  resp->set_category(r->category);
  resp->set_created(r->created);
  resp->set_stored_views(static_cast<std::uint32_t>(r->view_ids.size()));
  resp->set_category_views(r->category_views);
  for (std::uint64_t id : r->view_ids) resp->add_view_ids(id);
  *detail = "category=" + category + " views=" + std::to_string(r->view_ids.size()) +
            (r->replayed ? " replayed request_id=" + request_id : "");
  return grpc::Status::OK;
}

grpc::Status RecognizerService::TeachImpl(grpc::ServerContext* ctx, const v1::TeachRequest* req,
                                          v1::TeachResponse* resp) {
  RpcScope rpc("Teach", ctx, stats_);
  if (grpc::Status a = Allow(ctx, Role::kManage, "Teach"); !a.ok()) return rpc.Done(a);
  if (Status w = db_.CheckWritable(); !w.ok()) return rpc.Done(ToGrpc(w));
  LearnedMemory* memory = memory_.load();
  if (!memory) return rpc.Done(kLoading);
  if (Status s = ValidateCategoryLabel(req->category()); !s.ok()) return rpc.Done(ToGrpc(s));
  if (Status s = CheckRequestId(req->request_id()); !s.ok()) return rpc.Done(ToGrpc(s));
  if (req->views_size() == 0) {
    return rpc.Done({grpc::StatusCode::INVALID_ARGUMENT, "views is empty; send at least one view"});
  }
  if (static_cast<std::uint32_t>(req->views_size()) > config_.max_views_per_request) {
    return rpc.Done({grpc::StatusCode::INVALID_ARGUMENT,
                     "too many views (" + std::to_string(req->views_size()) + "); at most " +
                         std::to_string(config_.max_views_per_request) +
                         " per Teach, split them over several calls"});
  }
  // Every view is checked before any is encoded, and all are encoded in one batch (one CNN
  // forward for all views, in all their stored frames).
  const StoredFrames frames = memory->frames();
  if (Status room = RoomInQueue(static_cast<std::size_t>(req->views_size()) * FrameCount(frames));
      !room.ok()) {
    return rpc.Done(ToGrpc(room));
  }
  BatchingEncoder::Arrival arrival(queue_);
  std::vector<PreparedObject> objects;
  objects.reserve(static_cast<std::size_t>(req->views_size()));
  for (int i = 0; i < req->views_size(); ++i) {
    StatusOr<PreparedObject> object = PrepareCloud(req->views(i));
    if (!object.ok()) {
      return rpc.Done({ToGrpc(object.status().code()), "views[" + std::to_string(i) +
                                                           "]: " + object.status().message() +
                                                           " (nothing was stored)"});
    }
    objects.push_back(std::move(object).value());
  }
  std::vector<const PreparedObject*> batch;
  for (const PreparedObject& o : objects) batch.push_back(&o);
  StatusOr<std::vector<Descriptor>> descriptors = EncodeToStore(ctx, arrival, batch, frames);
  if (!descriptors.ok()) return rpc.Done(ToGrpc(descriptors.status()));
  std::vector<NewView> views;
  views.reserve(objects.size());
  for (std::size_t i = 0; i < objects.size(); ++i) {
    views.push_back(std::move(*MakeView(objects[i], std::move((*descriptors)[i]))));
  }
  return rpc.Done(StoreViews(ctx, req->category(), ViewSource::kTeach, std::move(views),
                             req->request_id(), resp, &rpc.detail));
}

grpc::Status RecognizerService::CorrectImpl(grpc::ServerContext* ctx, const v1::CorrectRequest* req,
                                            v1::CorrectResponse* resp) {
  RpcScope rpc("Correct", ctx, stats_);
  if (grpc::Status a = Allow(ctx, Role::kManage, "Correct"); !a.ok()) return rpc.Done(a);
  if (Status w = db_.CheckWritable(); !w.ok()) return rpc.Done(ToGrpc(w));
  LearnedMemory* memory = memory_.load();
  if (!memory) return rpc.Done(kLoading);
  if (Status s = ValidateCategoryLabel(req->category()); !s.ok()) return rpc.Done(ToGrpc(s));
  if (Status s = CheckRequestId(req->request_id()); !s.ok()) return rpc.Done(ToGrpc(s));
  const StoredFrames frames = memory->frames();
  const bool has_cloud =
      req->has_cloud() && (req->cloud().xyz_size() > 0 || !req->cloud().pcd().empty());
  std::shared_ptr<const NewView> recent;
  if (!req->view_id().empty()) {
    recent = recent_.Get(req->view_id());
    if (!recent && !has_cloud) {
      return rpc.Done(
          {grpc::StatusCode::NOT_FOUND, "view_id '" + req->view_id() +
                                            "' is unknown or has expired (recent views are kept " +
                                            std::to_string(config_.recent_views_ttl_seconds) +
                                            " s); resend the object in cloud"});
    }
  } else if (!has_cloud) {
    return rpc.Done({grpc::StatusCode::INVALID_ARGUMENT,
                     "give the view_id of a recent Recognize or the object's cloud"});
  }
  std::vector<NewView> views;
  if (recent && frames == StoredFrames::kObject) {
    views.push_back(*recent);  // its Recognize encoded it in its own frame: what is stored
  } else {
    // A recent view holds only its own frame's descriptor; under more stored frames its cloud
    // (validated by its Recognize) is framed again the same way and encoded in the other frames.
    const std::size_t encodes = FrameCount(frames) - (recent ? 1 : 0);
    if (Status room = RoomInQueue(encodes); !room.ok()) return rpc.Done(ToGrpc(room));
    BatchingEncoder::Arrival arrival(queue_);
    StatusOr<PreparedObject> object =
        recent ? PrepareObject(CloudFromXyz(recent->xyz.data(), recent->xyz.size()), config_.limits)
               : PrepareCloud(req->cloud());
    if (!object.ok()) return rpc.Done(ToGrpc(object.status()));
    const PreparedObject* one[] = {&*object};
    const Descriptor* own[] = {recent ? &recent->descriptor : nullptr};
    StatusOr<std::vector<Descriptor>> d = EncodeToStore(ctx, arrival, one, frames, own);
    if (!d.ok()) return rpc.Done(ToGrpc(d.status()));
    if (recent) {  // its xyz, colours and frame_id, with the descriptors of every frame
      views.push_back(NewView{std::move(d->front()), recent->xyz, recent->rgb, recent->frame_id});
    } else {
      views.push_back(std::move(*MakeView(*object, std::move(d->front()))));
    }
  }
  return rpc.Done(StoreViews(ctx, req->category(), ViewSource::kCorrect, std::move(views),
                             req->request_id(), resp, &rpc.detail));
}

grpc::Status RecognizerService::ListCategoriesImpl(grpc::ServerContext* ctx,
                                                   const v1::ListCategoriesRequest*,
                                                   v1::ListCategoriesResponse* resp) {
  RpcScope rpc("ListCategories", ctx, stats_);
  if (grpc::Status a = Allow(ctx, Role::kRecognize, "ListCategories"); !a.ok()) return rpc.Done(a);
  if (!memory_.load()) return rpc.Done(kLoading);
  StatusOr<std::vector<CategoryRecord>> cats = db_.ListCategories();
  if (!cats.ok()) return rpc.Done(ToGrpc(cats.status()));
  for (const CategoryRecord& c : *cats) FillCategoryInfo(c, resp->add_categories());
  rpc.detail = "categories=" + std::to_string(cats->size());
  return rpc.Done(grpc::Status::OK);
}

grpc::Status RecognizerService::GetMemoryInfoImpl(grpc::ServerContext* ctx,
                                                  const v1::GetMemoryInfoRequest*,
                                                  v1::GetMemoryInfoResponse* resp) {
  RpcScope rpc("GetMemoryInfo", ctx, stats_);
  if (grpc::Status a = Allow(ctx, Role::kRecognize, "GetMemoryInfo"); !a.ok()) return rpc.Done(a);
  LearnedMemory* memory = memory_.load();
  if (!memory) return rpc.Done(kLoading);
  const MemoryCounts counts = memory->Counts();
  resp->set_categories(counts.categories);
  resp->set_views(counts.views);
  resp->set_encoder(encoder_.name());
  resp->set_encoder_fingerprint(memory->fingerprint());
  resp->set_stored_frames(StoredFramesName(memory->frames()));
  resp->set_descriptor_size(static_cast<std::uint32_t>(encoder_.dimension()));
  resp->set_distance(DistanceName(distance_));
  resp->set_unknown_distance(unknown_distance_);
  resp->set_schema_version(static_cast<std::uint32_t>(db_.schema_version()));
  resp->set_database_path(db_.path());
  resp->set_database_bytes(db_.StorageBytes());
  resp->set_min_points(static_cast<std::uint32_t>(config_.limits.min_points));
  resp->set_max_points(static_cast<std::uint32_t>(config_.limits.max_points));
  resp->set_max_views_per_request(config_.max_views_per_request);
  resp->set_recent_views_capacity(config_.recent_views);
  resp->set_recent_views_ttl_seconds(config_.recent_views_ttl_seconds);
  resp->set_version(ORTHONET_VERSION);
  resp->set_neighbours(static_cast<std::uint32_t>(rule_.neighbours));
  resp->set_vote_rule(VoteRuleName(rule_.vote));
  resp->set_backup_dir(backup_dir_);
  resp->set_memory_precision(PrecisionName(memory->search_options().precision));
  resp->set_descriptor_ram_bytes(counts.views * memory->descriptor_bytes_per_view());
  resp->set_search_threads(static_cast<std::uint32_t>(memory->search_options().threads));
  resp->set_read_only(db_.read_only());
  resp->set_search_index(SearchIndexName(memory->search_options().index));
  resp->set_index_lists(static_cast<std::uint32_t>(memory->index_lists()));
  resp->set_index_probe(static_cast<std::uint32_t>(memory->search_options().index_probe));
  return rpc.Done(grpc::Status::OK);
}

grpc::Status RecognizerService::GetCategoryImpl(grpc::ServerContext* ctx,
                                                const v1::GetCategoryRequest* req,
                                                v1::GetCategoryResponse* resp) {
  RpcScope rpc("GetCategory", ctx, stats_);
  if (grpc::Status a = Allow(ctx, Role::kRecognize, "GetCategory"); !a.ok()) return rpc.Done(a);
  if (!memory_.load()) return rpc.Done(kLoading);
  if (Status s = CheckExistingLabel(req->category()); !s.ok()) return rpc.Done(ToGrpc(s));
  auto r = db_.GetCategory(req->category());
  if (!r.ok()) return rpc.Done(ToGrpc(r.status()));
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
  rpc.detail = "category=" + req->category() + " views=" + std::to_string(r->second.size());
  return rpc.Done(grpc::Status::OK);
}

grpc::Status RecognizerService::ForgetCategoryImpl(grpc::ServerContext* ctx,
                                                   const v1::ForgetCategoryRequest* req,
                                                   v1::ForgetCategoryResponse* resp) {
  RpcScope rpc("ForgetCategory", ctx, stats_);
  if (grpc::Status a = Allow(ctx, Role::kManage, "ForgetCategory"); !a.ok()) return rpc.Done(a);
  if (Status w = db_.CheckWritable(); !w.ok()) return rpc.Done(ToGrpc(w));
  LearnedMemory* memory = memory_.load();
  if (!memory) return rpc.Done(kLoading);
  if (Status s = CheckExistingLabel(req->category()); !s.ok()) return rpc.Done(ToGrpc(s));
  StatusOr<std::uint64_t> removed = memory->ForgetCategory(req->category());
  if (!removed.ok()) return rpc.Done(ToGrpc(removed.status()));
  resp->set_category(req->category());
  resp->set_removed_views(*removed);
  rpc.detail = "category=" + req->category() + " removed_views=" + std::to_string(*removed) +
               " client=" + ClientName(ctx);
  return rpc.Done(grpc::Status::OK);
}

grpc::Status RecognizerService::DeleteViewImpl(grpc::ServerContext* ctx,
                                               const v1::DeleteViewRequest* req,
                                               v1::DeleteViewResponse* resp) {
  RpcScope rpc("DeleteView", ctx, stats_);
  if (grpc::Status a = Allow(ctx, Role::kManage, "DeleteView"); !a.ok()) return rpc.Done(a);
  if (Status w = db_.CheckWritable(); !w.ok()) return rpc.Done(ToGrpc(w));
  LearnedMemory* memory = memory_.load();
  if (!memory) return rpc.Done(kLoading);
  if (req->view_id() == 0) {
    return rpc.Done({grpc::StatusCode::INVALID_ARGUMENT,
                     "view_id is missing; GetCategory lists a category's view ids"});
  }
  StatusOr<DeletedView> r = memory->DeleteView(req->view_id());
  if (!r.ok()) return rpc.Done(ToGrpc(r.status()));
  resp->set_view_id(req->view_id());
  resp->set_category(r->category);
  resp->set_category_views(r->category_views);
  resp->set_category_removed(r->category_views == 0);
  rpc.detail = "view=" + std::to_string(req->view_id()) + " category=" + r->category +
               " client=" + ClientName(ctx);
  return rpc.Done(grpc::Status::OK);
}

grpc::Status RecognizerService::RenameCategoryImpl(grpc::ServerContext* ctx,
                                                   const v1::RenameCategoryRequest* req,
                                                   v1::RenameCategoryResponse* resp) {
  RpcScope rpc("RenameCategory", ctx, stats_);
  if (grpc::Status a = Allow(ctx, Role::kManage, "RenameCategory"); !a.ok()) return rpc.Done(a);
  if (Status w = db_.CheckWritable(); !w.ok()) return rpc.Done(ToGrpc(w));
  LearnedMemory* memory = memory_.load();
  if (!memory) return rpc.Done(kLoading);
  if (Status s = CheckExistingLabel(req->category()); !s.ok()) return rpc.Done(ToGrpc(s));
  if (Status s = ValidateCategoryLabel(req->new_name()); !s.ok()) {
    return rpc.Done(ToGrpc(InvalidArgument("new_name: " + s.message())));
  }
  StatusOr<RenameResult> r = memory->RenameCategory(req->category(), req->new_name());
  if (!r.ok()) return rpc.Done(ToGrpc(r.status()));
  resp->set_category(req->new_name());
  resp->set_merged(r->merged);
  resp->set_moved_views(r->moved_views);
  resp->set_category_views(r->category_views);
  rpc.detail = "category=" + req->category() + " new_name=" + req->new_name() +
               (r->merged ? " merged" : "") + " client=" + ClientName(ctx);
  return rpc.Done(grpc::Status::OK);
}

grpc::Status RecognizerService::BackupImpl(grpc::ServerContext* ctx, const v1::BackupRequest* req,
                                           v1::BackupResponse* resp) {
  RpcScope rpc("Backup", ctx, stats_);
  if (grpc::Status a = Allow(ctx, Role::kManage, "Backup"); !a.ok()) return rpc.Done(a);
  if (!memory_.load()) return rpc.Done(kLoading);
  std::string name = req->file_name();
  if (name.empty()) {
    char stamp[32];
    const std::time_t now = std::time(nullptr);
    std::tm utc{};
    gmtime_r(&now, &utc);
    std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &utc);
    name = std::string("orthonet-backup-") + stamp + ".db";
  }
  const bool valid = name.size() <= 128 && name[0] != '.' &&
                     name.find_first_not_of(
                         "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                         "0123456789._-") == std::string::npos;
  if (!valid) {
    return rpc.Done({grpc::StatusCode::INVALID_ARGUMENT,
                     "file_name '" + name +
                         "' must be a plain file name: letters, digits and ._- only, no folders, "
                         "not starting with '.', at most 128 characters"});
  }
  const std::string path = (std::filesystem::path(backup_dir_) / name).string();
  const auto t0 = std::chrono::steady_clock::now();
  StatusOr<std::uint64_t> bytes = db_.Backup(path);
  if (!bytes.ok()) return rpc.Done(ToGrpc(bytes.status()));
  resp->set_path(path);
  resp->set_bytes(*bytes);
  resp->set_seconds(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  rpc.detail = "path=" + path + " bytes=" + std::to_string(*bytes) + " client=" + ClientName(ctx);
  return rpc.Done(grpc::Status::OK);
}

grpc::Status RecognizerService::GetStatsImpl(grpc::ServerContext* ctx, const v1::GetStatsRequest*,
                                             v1::GetStatsResponse* resp) {
  RpcScope rpc("GetStats", ctx, stats_);
  if (grpc::Status a = Allow(ctx, Role::kRecognize, "GetStats"); !a.ok()) {
    return rpc.Done(a);
  }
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
  if (LearnedMemory* memory = memory_.load()) {
    const MemoryCounts counts = memory->Counts();
    resp->set_categories(counts.categories);
    resp->set_views(counts.views);
  }
  resp->set_database_bytes(db_.StorageBytes());
  if (const BatchingEncoder* queue = queue_) {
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
  return rpc.Done(grpc::Status::OK);
}

// An exception escaping a handler would end the daemon for every client: each RPC is guarded, and
// whatever slipped through becomes INTERNAL with nothing applied beyond what was committed. The
// handler also holds a pass of the shutdown gate while it runs; once shutdown began it is refused.
template <typename F>
grpc::Status RecognizerService::Guarded(const char* method, grpc::ServerContext* ctx, F&& body) {
  std::optional<RequestGate::Pass> pass = gate_.Enter();
  if (!pass) {
    log::Rpc(method, ctx->peer(), "UNAVAILABLE", 0.0, kShuttingDown.error_message());
    stats_.Record(method, "UNAVAILABLE", 0.0);
    return kShuttingDown;
  }
  try {
    return body();
  } catch (const std::exception& e) {
    log::Error(std::string(method) + ": unexpected exception: " + e.what());
    return {grpc::StatusCode::INTERNAL, std::string("internal error: ") + e.what()};
  } catch (...) {
    log::Error(std::string(method) + ": unexpected exception");
    return {grpc::StatusCode::INTERNAL, "internal error"};
  }
}

void RecognizerService::StopAccepting() { gate_.Close(); }

bool RecognizerService::WaitForHandlers(std::chrono::steady_clock::time_point deadline) {
  return gate_.WaitIdle(deadline);
}

std::size_t RecognizerService::handlers_running() const { return gate_.in_flight(); }

grpc::Status RecognizerService::Recognize(grpc::ServerContext* ctx, const v1::RecognizeRequest* req,
                                          v1::RecognizeResponse* resp) {
  return Guarded("Recognize", ctx, [&] { return RecognizeImpl(ctx, req, resp); });
}

grpc::Status RecognizerService::Teach(grpc::ServerContext* ctx, const v1::TeachRequest* req,
                                      v1::TeachResponse* resp) {
  return Guarded("Teach", ctx, [&] { return TeachImpl(ctx, req, resp); });
}

grpc::Status RecognizerService::Correct(grpc::ServerContext* ctx, const v1::CorrectRequest* req,
                                        v1::CorrectResponse* resp) {
  return Guarded("Correct", ctx, [&] { return CorrectImpl(ctx, req, resp); });
}

grpc::Status RecognizerService::ListCategories(grpc::ServerContext* ctx,
                                               const v1::ListCategoriesRequest* req,
                                               v1::ListCategoriesResponse* resp) {
  return Guarded("ListCategories", ctx, [&] { return ListCategoriesImpl(ctx, req, resp); });
}

grpc::Status RecognizerService::GetMemoryInfo(grpc::ServerContext* ctx,
                                              const v1::GetMemoryInfoRequest* req,
                                              v1::GetMemoryInfoResponse* resp) {
  return Guarded("GetMemoryInfo", ctx, [&] { return GetMemoryInfoImpl(ctx, req, resp); });
}

grpc::Status RecognizerService::GetCategory(grpc::ServerContext* ctx,
                                            const v1::GetCategoryRequest* req,
                                            v1::GetCategoryResponse* resp) {
  return Guarded("GetCategory", ctx, [&] { return GetCategoryImpl(ctx, req, resp); });
}

grpc::Status RecognizerService::ForgetCategory(grpc::ServerContext* ctx,
                                               const v1::ForgetCategoryRequest* req,
                                               v1::ForgetCategoryResponse* resp) {
  return Guarded("ForgetCategory", ctx, [&] { return ForgetCategoryImpl(ctx, req, resp); });
}

grpc::Status RecognizerService::DeleteView(grpc::ServerContext* ctx,
                                           const v1::DeleteViewRequest* req,
                                           v1::DeleteViewResponse* resp) {
  return Guarded("DeleteView", ctx, [&] { return DeleteViewImpl(ctx, req, resp); });
}

grpc::Status RecognizerService::RenameCategory(grpc::ServerContext* ctx,
                                               const v1::RenameCategoryRequest* req,
                                               v1::RenameCategoryResponse* resp) {
  return Guarded("RenameCategory", ctx, [&] { return RenameCategoryImpl(ctx, req, resp); });
}

grpc::Status RecognizerService::Backup(grpc::ServerContext* ctx, const v1::BackupRequest* req,
                                       v1::BackupResponse* resp) {
  return Guarded("Backup", ctx, [&] { return BackupImpl(ctx, req, resp); });
}

grpc::Status RecognizerService::GetStats(grpc::ServerContext* ctx, const v1::GetStatsRequest* req,
                                         v1::GetStatsResponse* resp) {
  return Guarded("GetStats", ctx, [&] { return GetStatsImpl(ctx, req, resp); });
}

}  // namespace orthonet
