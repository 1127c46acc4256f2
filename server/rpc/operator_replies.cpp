#include "orthonet/core/classifier/descriptor_classifier.h"
#include "orthonet/core/images/png.h"
#include "rpc/proto_convert.h"

// The replies of the operators' RPCs (proto_convert.h): categories and views, a view's images,
// the classifier head, GetMemoryInfo and GetStats.
namespace orthonet {

void FillCategoryInfo(const CategoryRecord& c, v1::CategoryInfo* info) {
  info->set_name(c.name);
  info->set_views(c.views);
  info->set_taught_views(c.taught_views);
  info->set_corrected_views(c.corrected_views);
  info->set_created_at(c.created_at);
  info->set_updated_at(c.updated_at);
  info->set_objects(c.objects);
}

Status FillViewImages(std::uint64_t view_id, const StoredViewImages& drawn,
                      v1::GetViewImagesResponse* resp) {
  resp->set_view_id(view_id);
  resp->set_category(drawn.category);
  resp->set_points(drawn.points);
  for (ViewPlane plane : kAllViews) {
    const cv::Mat& image = drawn.images[static_cast<std::size_t>(plane)];
    StatusOr<std::string> png = EncodePng(image);
    if (!png.ok()) {
      return Internal("cannot encode the " + std::string(ViewPlaneName(plane)) + " image of view " +
                      std::to_string(view_id) + " as PNG: " + png.status().message());
    }
    v1::ViewImage* out = resp->add_images();
    out->set_plane(ViewPlaneName(plane));
    out->set_width(static_cast<std::uint32_t>(image.cols));
    out->set_height(static_cast<std::uint32_t>(image.rows));
    out->set_png(std::move(*png));
  }
  return Status::Ok();
}

void FillViewInfo(const ViewRecord& v, v1::ViewInfo* info) {
  info->set_id(v.id);
  info->set_object(v.object);
  info->set_source(ViewSourceName(v.source));
  info->set_points(v.points);
  info->set_frame_id(v.frame_id);
  info->set_client(v.client);
  info->set_request_id(v.request_id);
  info->set_created_at(v.created_at);
  info->set_encoder_fingerprint(v.encoder);
}

void FillClassifierInfo(ClassifierMode mode, const ClassifierHead& head,
                        v1::GetClassifierInfoResponse* resp) {
  const HeadStatus s = head.status();
  resp->set_mode(ClassifierModeName(mode));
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

ClassifierTrainingRequest TrainingRequestFromProto(const v1::TrainClassifierRequest& req) {
  ClassifierTrainingRequest out;
  out.linear = req.linear();
  out.hidden_layers.assign(req.hidden_layers().begin(), req.hidden_layers().end());
  out.epochs = req.epochs();
  out.learning_rate = req.learning_rate();
  out.seed = req.seed();
  out.frames = req.frames();
  out.wait = req.wait();
  return out;
}

void FillMemoryInfo(const MemoryInfoSources& in, v1::GetMemoryInfoResponse* resp) {
  const ServerConfig& config = in.config;
  const LearnedMemory& memory = in.memory;
  const MemoryCounts counts = memory.Counts();
  resp->set_categories(counts.categories);
  resp->set_views(counts.views);
  resp->set_encoder(in.encoder.name());
  resp->set_encoder_fingerprint(memory.fingerprint());
  resp->set_cnn_engine(in.encoder.network_engine());
  resp->set_stored_frames(StoredFramesName(memory.frames()));
  resp->set_descriptor_size(static_cast<std::uint32_t>(in.encoder.dimension()));
  resp->set_distance(DistanceName(config.distance));
  resp->set_unknown_distance(in.recognition.unknown_distance());
  resp->set_novelty_threshold(memory.novelty_threshold());
  resp->set_scene_max_points(config.scene.max_points);
  resp->set_schema_version(static_cast<std::uint32_t>(in.store.schema_version));
  resp->set_database_path(in.store.path);
  resp->set_database_bytes(in.store.bytes);
  resp->set_min_points(static_cast<std::uint32_t>(config.limits.min_points));
  resp->set_max_points(static_cast<std::uint32_t>(config.limits.max_points));
  resp->set_max_views_per_request(config.max_views_per_request);
  resp->set_recent_views_capacity(config.recent_views);
  resp->set_recent_views_ttl_seconds(config.recent_views_ttl_seconds);
  resp->set_version(ORTHONET_VERSION);
  resp->set_neighbours(static_cast<std::uint32_t>(in.recognition.rule().neighbours));
  resp->set_vote_rule(VoteRuleName(in.recognition.rule().vote));
  resp->set_backup_dir(in.backup_dir);
  resp->set_memory_precision(PrecisionName(memory.search_options().precision));
  resp->set_descriptor_ram_bytes(counts.views * memory.descriptor_bytes_per_view());
  resp->set_search_threads(static_cast<std::uint32_t>(memory.search_options().threads));
  resp->set_read_only(in.store.read_only);
  resp->set_search_index(SearchIndexName(memory.search_options().index));
  resp->set_index_lists(static_cast<std::uint32_t>(memory.index_lists()));
  resp->set_index_probe(static_cast<std::uint32_t>(memory.search_options().index_probe));
  resp->set_memory_version(memory.version());
  resp->set_database_backend(in.store.backend);
  resp->set_store_problem(in.store_problem);
  const TrackLimits& tracks = in.recognition.track_limits();
  resp->set_track_max(static_cast<std::uint32_t>(tracks.max_tracks));
  resp->set_track_views(static_cast<std::uint32_t>(tracks.views_per_track));
  resp->set_track_ttl_seconds(static_cast<std::uint32_t>(tracks.ttl.count()));
  resp->set_track_memory_bytes(tracks.max_bytes);
  resp->set_track_key_views(config.track_key_views);
  const TrackUsage held = in.recognition.track_usage();
  resp->set_tracks_held(static_cast<std::uint32_t>(held.tracks));
  resp->set_track_views_held(held.views);
  resp->set_track_bytes_held(held.bytes);
  resp->set_tracks_evicted(held.evicted);
  resp->set_tracks_expired(held.expired);
}

void FillStats(const RpcStats& stats, const LearnedMemory* memory, std::uint64_t database_bytes,
               const BatchingEncoder* queue, v1::GetStatsResponse* resp) {
  resp->set_uptime_seconds(stats.uptime_seconds());
  for (const MethodStats& m : stats.Snapshot()) {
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
  if (memory != nullptr) {
    const MemoryCounts counts = memory->Counts();
    resp->set_categories(counts.categories);
    resp->set_views(counts.views);
  }
  resp->set_database_bytes(database_bytes);
  if (queue != nullptr) {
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
}

}  // namespace orthonet
