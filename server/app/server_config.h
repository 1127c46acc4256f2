// ServerConfig: everything orthonetd can be told, typed, with its defaults. daemon/config.h
// reads it from a config file and command-line flags (and documents every key); the app's
// classes take it as it is.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "app/classifier_mode.h"
#include "orthonet/core/encoders/encoder_factory.h"
#include "orthonet/core/geometry/object_cleanup.h"
#include "orthonet/core/geometry/stored_frames.h"
#include "orthonet/core/geometry/validation.h"
#include "orthonet/core/memory/descriptor_matrix.h"
#include "orthonet/core/memory/distance.h"
#include "orthonet/core/memory/instance_memory.h"
#include "orthonet/core/memory/open_set.h"
#include "orthonet/core/memory/track_fusion.h"
#include "orthonet/core/memory/vote_rule.h"
#include "orthonet/core/scenes/scene_segmentation.h"
#include "orthonet/core/status.h"

namespace orthonet {

// The daemon runs OrthographicNet unless told otherwise (core's own default is the weight-free
// GOOD, which every tool can run).
inline EncoderSettings DaemonEncoderDefaults() {
  EncoderSettings settings;
  settings.kind = "cnn";
  return settings;
}

struct ServerConfig {
  std::string listen = "127.0.0.1:50051";
  std::string database = "orthonet.db";
  // Open the database read-only: recognise from a frozen memory (a read-only mount, a memory
  // shipped with the robot) and refuse every write. Without it an unwritable file is refused.
  bool read_only = false;
  std::string log_level = "info";
  // OrthographicNet by default; encoder.cnn.model_path empty = found by LocateModel
  // (model_locator.h). encoder = good is the weight-free fallback.
  EncoderSettings encoder = DaemonEncoderDefaults();
  DistanceKind distance = DistanceKind::kChiSquared;
  // Nearest views that decide: 1 = the paper's nearest-view rule; k > 1 = the k nearest, by
  // vote_rule. Unset ("auto"): the encoder's measured best (Encoder::default_neighbour_rule).
  std::optional<std::uint32_t> neighbours;
  // With neighbours > 1: majority (the k nearest views vote) or local-mean (the category whose
  // own k nearest views are nearest on average wins; core/vote_rule.h). Unset ("auto"): the
  // encoder's.
  std::optional<VoteRule> vote_rule;
  // The frames each taught view is stored under (core/stored_frames.h): object (its own, the
  // paper's memory) or all-signs (all four sign choices of its axes; 4x the CNN work per taught
  // view and 4x the descriptors). Unset ("auto"): the encoder's (cnn all-signs, others object).
  // A memory is written under one setting; changing it needs --reencode.
  std::optional<StoredFrames> stored_frames;
  // Queries farther than this from every stored view are answered "unknown"; 0 disables it;
  // unset ("auto") means the encoder's calibrated default.
  std::optional<float> unknown_distance;
  // "unknown" calibrated on the memory itself (core/open_set.h): on by default; unknown_distance
  // decides when it is off, or while no category has two views.
  bool unknown_calibration = true;
  OpenSetOptions open_set;
  // Who answers Recognize: the instance memory, the trained head for the categories it was
  // trained on (TrainClassifier; the memory answers for the others), or auto: the head once
  // there is one. Its predictions run on classifier_threads threads, and so does training.
  ClassifierMode classifier = ClassifierMode::kAuto;
  std::uint32_t classifier_threads = 1;
  // How the learned descriptors are held in RAM for the nearest-view scan: float16 (half the RAM
  // and faster scans; queries are rounded alike, ModelNet10's answers are unchanged) or
  // float32. The database always keeps float32, so switching back loses nothing.
  DescriptorPrecision memory_precision = DescriptorPrecision::kFloat16;
  // Threads of one nearest-view scan over a large memory; 0 = one per hardware thread.
  std::uint32_t search_threads = 0;
  // "exact": every query is compared with every stored view; "clusters": once the memory holds
  // 20,000 descriptors (views x stored frames) or more at start-up, an inverted file
  // (core/cluster_index.h) and a query scans the index_probe lists nearest to it — approximate,
  // for very large memories.
  SearchIndex search_index = SearchIndex::kExact;
  std::uint32_t index_probe = 32;
  ValidationLimits limits;
  // What a view goes through before its frame (core/object_cleanup.h): downsampling of dense
  // clouds, outlier removal, the object's main clusters. Views are stored as received.
  CleanupOptions cleanup = SensorCleanupDefaults();
  // The object frame (core/reference_frame.h): the paper's principal axes, or, with frame.up
  // (the direction that is up in the clouds' coordinates), upright frames. Changing between the
  // two needs --reencode.
  FrameOptions frame;
  // How RecognizeScene cuts a frame into objects (core/scene_segmentation.h); a request may
  // narrow the object sizes, the count and the region.
  SceneOptions scene;
  std::uint32_t max_views_per_request = 64;
  std::uint32_t max_message_bytes = 64u << 20;
  // Most RPCs handled at once (gRPC's thread quota); beyond it new calls get RESOURCE_EXHAUSTED.
  std::uint32_t max_rpc_threads = 64;
  // Cross-request batching of the CNN (see core/batching_encoder.h): most objects per forward
  // (0 = none: every request runs its own forward), how long a batch may wait for requests on
  // their way (still being decoded, or as many as the last batch held; never for a lone one), and
  // how many objects may wait before new requests get RESOURCE_EXHAUSTED.
  std::uint32_t cnn_batch_objects = 8;
  std::uint32_t cnn_batch_wait_us = 10000;
  // A Teach counts one object per view and stored frame: 256 admits a full Teach of 64 views
  // stored under all four signs (a request larger than the bound waits for an empty queue).
  std::uint32_t cnn_queue_objects = 256;
  std::uint32_t recent_views = 4096;
  std::uint32_t recent_views_ttl_seconds = 900;
  // Tracks (RecognizeRequest.track_id, app/track_store.h): their bounds, how a track's views
  // answer together, and how many key views a Teach or Correct by track stores.
  std::uint32_t track_max = 1024;
  std::uint32_t track_views = 32;
  std::uint32_t track_ttl_seconds = 60;
  std::uint32_t track_memory_mb = 256;
  TrackFusion track_fusion = TrackFusion::kMeanScore;
  std::uint32_t track_key_views = 8;
  // Camera streams of RecognizeScene (app/scene_streams.h): how many are followed, how many
  // frames an object may go unseen and keep its track_id, and how far (x its box diagonal) its
  // box may move between frames.
  std::uint32_t stream_max = 64;
  std::uint32_t stream_missed_frames = 5;
  float stream_gate = 0.5f;
  // RAM for the streams' last frames kept for GetStreamFrame (rpc/stream_frames.h), MiB; 0 =
  // none kept.
  std::uint32_t stream_frames_mb = 64;
  // How often to look for commits of other processes sharing the database file (0 = never).
  std::uint32_t sync_interval_ms = 100;
  // On SIGTERM/SIGINT, how long the calls already running may take to finish before they are
  // cancelled. Idle client connections do not hold the shutdown up.
  std::uint32_t shutdown_grace_ms = 5000;
  // Backup writes its copies here; empty = the database's folder.
  std::string backup_dir;
  // Bearer tokens with roles ("recognize" / "manage" TOKEN per line); empty = no authorization.
  std::string tokens_file;
  // TLS: server certificate chain and key (PEM); with tls_client_ca, clients must present a
  // certificate signed by it (mutual TLS). Empty = plaintext.
  std::string tls_cert, tls_key, tls_client_ca;
};

}  // namespace orthonet
