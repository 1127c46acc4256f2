// orthonetd's configuration keys: one typed entry each (config_option.h), in --help's order.
#include "daemon/config_option.h"

#include <cstdint>
#include <limits>

#include "orthonet/core/encoders/encoder_defaults.h"
#include "orthonet/core/encoders/encoder_keys.h"
#include "orthonet/core/encoders/view_renderer.h"
#include "orthonet/core/geometry/cleanup_keys.h"
#include "orthonet/core/memory/open_set_keys.h"
#include "orthonet/core/scenes/scene_keys.h"
#include "orthonet/storage/memory_store.h"

namespace orthonet::config {

const std::vector<Option>& Options() {
  static const std::vector<Option> options = [] {
    std::vector<Option> keys = {
        K::Text(
            "listen", "address to serve on: host:port, or unix:/path/to.sock",
            [](ServerConfig& c) -> std::string& { return c.listen; }, "host:port or unix:PATH"),
        K::Text(
            "database",
            "where the learned memory lives: an SQLite file (created if missing), or a PostgreSQL "
            "database shared by a fleet of daemons, postgresql://USER@HOST:PORT/DATABASE (a libpq "
            "URI; put the password in ~/.pgpass or PGPASSFILE, or PGPASSWORD, not in the URI)",
            [](ServerConfig& c) -> std::string& { return c.database; },
            "a file path or postgresql:// URI"),
        K::Bool(
            "read_only",
            "true: serve an existing memory without ever writing the file (Recognize and the read "
            "RPCs work; Teach, Correct and every change get FAILED_PRECONDITION)",
            [](ServerConfig& c) -> bool& { return c.read_only; }),
        K::Word(
            "log_level", "what is logged: one line per RPC at info",
            [](ServerConfig& c) -> std::string& { return c.log_level; },
            {"trace", "debug", "info", "warn", "error", "off"},
            "trace, debug, info, warn, error or off"),
        K::Word(
            "encoder",
            "descriptor: cnn (OrthographicNet, needs the model: see cnn_model), good (weight-free "
            "GOOD, no model file) or vfh (PCL's VFH, an evaluation baseline)",
            [](ServerConfig& c) -> std::string& { return c.encoder.kind; }, {"cnn", "good", "vfh"},
            "cnn, good or vfh"),
    };
    // The encoder's keys, the same entries orthonet-eval's flags use.
    K::LiftInto<EncoderSettings>(keys, EncoderKeys(),
                                 [](ServerConfig& c) -> EncoderSettings& { return c.encoder; });
    const std::vector<Option> rest = {
        {"cnn_model",
         "ONNX backbone for encoder = cnn (e.g. MobileNet-v2, 1280-d 'feature' output); auto = "
         "mobilenetv2-12-int8-dequant-f32.onnx from $ORTHONET_MODEL_DIR, else from "
         "share/orthonet/models beside the binary's folder (/usr/share/orthonet/models when "
         "installed from the package, build/share/orthonet/models in the build tree)",
         "auto or a file path",
         [](ServerConfig& c, const std::string& v) {
           c.encoder.cnn.model_path = v == "auto" ? std::string() : v;
           return Status::Ok();
         },
         [](const ServerConfig& c) {
           return c.encoder.cnn.model_path.empty() ? std::string("auto") : c.encoder.cnn.model_path;
         }},
        K::Number<std::uint32_t>(
            "cnn_batch_objects",
            "most objects (3 images each) in one CNN batch, gathered from concurrent requests (run "
            "in forwards of 1, 2, 4 or 8 objects); 0 = no cross-request batching",
            [](ServerConfig& c) -> std::uint32_t& { return c.cnn_batch_objects; }),
        K::Number<std::uint32_t>(
            "cnn_batch_wait_us",
            "how long a CNN batch may wait for requests on their way (still being decoded, or from "
            "the clients that were there when the last batch ended), in us; not for a lone client; "
            "0 = batch only what is already waiting",
            [](ServerConfig& c) -> std::uint32_t& { return c.cnn_batch_wait_us; }),
        K::Number<std::uint32_t>(
            "cnn_queue_objects",
            "most objects waiting for the CNN (a Recognize is one, a Teach one per view and stored "
            "frame: 4 per view with stored_frames = all-signs, 3 for a Correct of a recent view); "
            "a "
            "request that would exceed it gets RESOURCE_EXHAUSTED, one larger than it is admitted "
            "only when none is waiting",
            [](ServerConfig& c) -> std::uint32_t& { return c.cnn_queue_objects; }),
        K::Enum<DistanceKind>(
            "distance", "nearest-neighbour distance (chi2: the paper's)",
            [](ServerConfig& c) -> DistanceKind& { return c.distance; }, "chi2, js, l2 or cosine",
            OrSay<DistanceKind>("distance", "chi2, js, l2 or cosine",
                                [](const std::string& t) { return ParseDistance(t); }),
            [](DistanceKind d) { return std::string(DistanceName(d)); }),
        K::Auto<std::uint32_t>(
            "neighbours",
            "1 = the nearest view decides (paper); k > 1 = the k nearest views decide, by "
            "vote_rule; auto = the encoder's measured best (cnn " +
                Str(kCnnDefaults.rule.neighbours) + ", good " + Str(kGoodDefaults.rule.neighbours) +
                ", vfh " + Str(kVfhDefaults.rule.neighbours) + ")",
            [](ServerConfig& c) -> std::optional<std::uint32_t>& { return c.neighbours; },
            "a number from 1 to " + Str(NeighbourRule::kMaxNeighbours),
            NumberBetween<std::uint32_t>("neighbours", 1, NeighbourRule::kMaxNeighbours),
            [](std::uint32_t k) { return Str(k); }),
        K::Auto<VoteRule>(
            "vote_rule",
            "with neighbours > 1: majority (the k nearest views vote) or local-mean (the category "
            "whose own k nearest views are nearest on average); auto = the encoder's (cnn " +
                std::string(VoteRuleName(kCnnDefaults.rule.vote)) + ", good " +
                VoteRuleName(kGoodDefaults.rule.vote) + ", vfh " +
                VoteRuleName(kVfhDefaults.rule.vote) + ")",
            [](ServerConfig& c) -> std::optional<VoteRule>& { return c.vote_rule; },
            "majority or local-mean", ParseVoteRule,
            [](VoteRule r) { return std::string(VoteRuleName(r)); }),
        K::Auto<StoredFrames>(
            "stored_frames",
            "frames each taught view is stored under: object (its own, the paper's) or all-signs "
            "(all four sign choices of its axes, so a query whose sign step went the other way "
            "still matches; 4x the CNN work per taught view and 4x the descriptors); auto = the "
            "encoder's (cnn " +
                std::string(StoredFramesName(kCnnDefaults.stored_frames)) + ", good " +
                StoredFramesName(kGoodDefaults.stored_frames) + ", vfh " +
                StoredFramesName(kVfhDefaults.stored_frames) + "); changing it needs --reencode",
            [](ServerConfig& c) -> std::optional<StoredFrames>& { return c.stored_frames; },
            "object or all-signs",
            OrSay<StoredFrames>("stored_frames", "object, all-signs or auto",
                                [](const std::string& t) { return ParseStoredFrames(t); }),
            [](StoredFrames f) { return std::string(StoredFramesName(f)); }),
        Option{"frame_up",
               "the direction that is up in the clouds' coordinates, for upright object frames: Z "
               "along it, X the principal axis across it, so that a partial or noisy view cannot "
               "tip the frame over (0,0,1 for clouds in a z-up robot frame such as ROS's "
               "base_link, 0,-1,0 for a level camera's optical frame); none = the paper's "
               "principal axes. It frames the cnn's projections, vfh's viewpoint and the pose "
               "(good makes its own frame); turning it on or off needs --reencode",
               "none or x,y,z",
               [](ServerConfig& c, const std::string& text) {
                 StatusOr<std::optional<Eigen::Vector3d>> up = ParseUpDirection(text);
                 if (!up.ok()) return InvalidArgument("frame_up: " + up.status().message());
                 c.frame.up = *up;
                 return Status::Ok();
               },
               [](const ServerConfig& c) { return UpDirectionText(c.frame.up); }},
        K::Auto<float>(
            "unknown_distance",
            "without unknown_calibration (or before it can calibrate): answer \"unknown\" when "
            "the nearest view is farther; 0 = never; auto = the encoder's "
            "calibrated default (good " +
                Str(kGoodUnknownDistance) + "; cnn with chi2 and max pooling " +
                Str(CnnUnknownDistance(Pooling::kMax)) + ", avg " +
                Str(CnnUnknownDistance(Pooling::kAvg)) + ", concat " +
                Str(CnnUnknownDistance(Pooling::kConcat)) + "; vfh " + Str(kVfhUnknownDistance) +
                ")",
            [](ServerConfig& c) -> std::optional<float>& { return c.unknown_distance; },
            "a number >= 0",
            [](const std::string& t) -> StatusOr<float> {
              float d = 0;
              ORTHONET_RETURN_IF_ERROR(ParseNumber("unknown_distance", t, d));
              return d;
            },
            [](float d) { return Str(d); }),
        K::Bool(
            "unknown_calibration",
            "true: \"unknown\" is decided by the memory's own calibration (an answer's distance "
            "over its category's typical distance between its own objects, against a quantile of "
            "the stored views' own; refreshed as views come and go), with unknown_distance only "
            "until some category has two views; false: by unknown_distance alone",
            [](ServerConfig& c) -> bool& { return c.unknown_calibration; }),
    };
    keys.insert(keys.end(), rest.begin(), rest.end());
    // The calibrated open set's keys, the same entries orthonet-eval's flags use.
    K::LiftInto<OpenSetOptions>(keys, OpenSetKeys(),
                                [](ServerConfig& c) -> OpenSetOptions& { return c.open_set; });
    const std::vector<Option> more = {
        K::Enum<ClassifierMode>(
            "classifier",
            "who answers Recognize: memory (the instance memory alone), head (the trained head, "
            "TrainClassifier, for the categories it was trained on and the memory for the others; "
            "Recognize fails while there is no head) or auto (head once there is one, else memory)",
            [](ServerConfig& c) -> ClassifierMode& { return c.classifier; }, "memory, head or auto",
            ParseClassifierMode,
            [](ClassifierMode m) { return std::string(ClassifierModeName(m)); }),
        K::Number<std::uint32_t>(
            "classifier_threads",
            "threads of the classifier head's training and predictions (training runs beside "
            "recognition: 1 leaves the other core to it)",
            [](ServerConfig& c) -> std::uint32_t& { return c.classifier_threads; }, 1u, 256u),
        K::Enum<DescriptorPrecision>(
            "memory_precision",
            "descriptors in RAM: float16 (half the RAM, faster scans; queries are rounded alike; "
            "values up to 65504: a view or query beyond it, e.g. from a very large colour_weight, "
            "is refused with FAILED_PRECONDITION) or float32; the database keeps float32 either "
            "way",
            [](ServerConfig& c) -> DescriptorPrecision& { return c.memory_precision; },
            "float16 or float32",
            OrSay<DescriptorPrecision>("memory_precision", "float32 or float16",
                                       [](const std::string& t) { return ParsePrecision(t); }),
            [](DescriptorPrecision p) { return std::string(PrecisionName(p)); }),
        K::Number<std::uint32_t>(
            "search_threads",
            "threads of one nearest-view scan when the memory is large (over ~1.6k descriptors of "
            "1280 values: views x stored frames); 0 = one per hardware thread",
            [](ServerConfig& c) -> std::uint32_t& { return c.search_threads; }, 0u, 256u),
        K::Enum<SearchIndex>(
            "search_index",
            "exact (every query against every stored view) or clusters (an inverted file of about "
            "sqrt(descriptors) lists, built at start-up and at each reload once the memory holds "
            "20000 descriptors, views x stored frames: approximate, for very large memories)",
            [](ServerConfig& c) -> SearchIndex& { return c.search_index; }, "exact or clusters",
            OrSay<SearchIndex>("search_index", "exact or clusters",
                               [](const std::string& t) { return ParseSearchIndex(t); }),
            [](SearchIndex i) { return std::string(SearchIndexName(i)); }),
        K::Number<std::uint32_t>(
            "index_probe", "lists of the cluster index a query scans (search_index = clusters)",
            [](ServerConfig& c) -> std::uint32_t& { return c.index_probe; }, 1u, 65536u),
    };
    keys.insert(keys.end(), more.begin(), more.end());
    // The cleanup's and the scene segmentation's keys, the same entries orthonet-eval uses.
    K::LiftInto<CleanupOptions>(keys, CleanupKeys(),
                                [](ServerConfig& c) -> CleanupOptions& { return c.cleanup; });
    K::LiftInto<SceneOptions>(keys, SceneKeys(),
                              [](ServerConfig& c) -> SceneOptions& { return c.scene; });
    const std::vector<Option> tail = {
        K::Number<std::size_t>(
            "min_points", "fewest points accepted per view",
            [](ServerConfig& c) -> std::size_t& { return c.limits.min_points; }, std::size_t{3}),
        K::Number<std::size_t>("max_points", "most points accepted per view",
                               [](ServerConfig& c) -> std::size_t& { return c.limits.max_points; }),
        K::Number<std::uint32_t>(
            "max_views_per_request", "most views in one Teach",
            [](ServerConfig& c) -> std::uint32_t& { return c.max_views_per_request; }, 1u),
        K::Number<std::uint32_t>(
            "max_message_bytes",
            "largest request accepted, bytes (below 1 KiB no request would fit; gRPC's own limit "
            "is 2 GiB - 1)",
            [](ServerConfig& c) -> std::uint32_t& { return c.max_message_bytes; }, 1024u,
            static_cast<std::uint32_t>(std::numeric_limits<std::int32_t>::max())),
        K::Number<std::uint32_t>(
            "max_rpc_threads",
            "most RPCs handled at once; beyond it new calls get RESOURCE_EXHAUSTED (0 = no limit)",
            [](ServerConfig& c) -> std::uint32_t& { return c.max_rpc_threads; }),
        K::Number<std::uint32_t>("recent_views",
                                 "how many recent Recognize views Correct can refer to by view_id",
                                 [](ServerConfig& c) -> std::uint32_t& { return c.recent_views; }),
        K::Number<std::uint32_t>(
            "recent_views_ttl_seconds", "how long a recent view stays available to Correct",
            [](ServerConfig& c) -> std::uint32_t& { return c.recent_views_ttl_seconds; }),
        K::Number<std::uint32_t>(
            "track_max",
            "most tracks (RecognizeRequest.track_id) held at once; beyond it the least recently "
            "seen is forgotten",
            [](ServerConfig& c) -> std::uint32_t& { return c.track_max; }, 1u),
        K::Number<std::uint32_t>(
            "track_views",
            "most views a track holds and answers from; beyond it its oldest view is dropped",
            [](ServerConfig& c) -> std::uint32_t& { return c.track_views; }, 1u, 1024u),
        K::Number<std::uint32_t>(
            "track_ttl_seconds", "how long a track not seen again is kept",
            [](ServerConfig& c) -> std::uint32_t& { return c.track_ttl_seconds; }, 1u),
        K::Number<std::uint32_t>(
            "track_memory_mb",
            "RAM all tracks may hold together, MiB (views' clouds, colours, descriptors); beyond "
            "it the least recently seen tracks are forgotten",
            [](ServerConfig& c) -> std::uint32_t& { return c.track_memory_mb; }, 1u),
        K::Enum<TrackFusion>(
            "track_fusion",
            "how a track's views answer together: mean (every category's score averaged over the "
            "views), vote (each view's answer is a vote), ratio (each view's scores over its best, "
            "averaged), novelty (each view's novelty for every category, averaged) or best (each "
            "category's best score over the views)",
            [](ServerConfig& c) -> TrackFusion& { return c.track_fusion; },
            "mean, vote, ratio, novelty or best",
            OrSay<TrackFusion>("track_fusion", "mean, vote, ratio, novelty or best",
                               [](const std::string& t) { return ParseTrackFusion(t); }),
            [](TrackFusion f) { return std::string(TrackFusionName(f)); }),
        K::Number<std::uint32_t>(
            "track_key_views",
            "most views a Teach or Correct by track_id stores: the track's key views, picked to "
            "cover how different its views are",
            [](ServerConfig& c) -> std::uint32_t& { return c.track_key_views; }, 1u, 64u),
        K::Number<std::uint32_t>(
            "stream_max",
            "most camera streams (RecognizeSceneRequest.stream_id) followed at once; beyond it "
            "the least recently seen is let go",
            [](ServerConfig& c) -> std::uint32_t& { return c.stream_max; }, 1u),
        K::Number<std::uint32_t>(
            "stream_missed_frames",
            "frames of its stream an object may go unseen (occluded) and keep its track_id",
            [](ServerConfig& c) -> std::uint32_t& { return c.stream_missed_frames; }),
        K::Number<float>(
            "stream_gate",
            "farthest an object's box centre may move between frames of its stream and keep its "
            "track_id, in its box diagonals (in the fixed frame of world_from_camera)",
            [](ServerConfig& c) -> float& { return c.stream_gate; }, 0.01f, 10.0f),
        K::Number<std::uint32_t>(
            "stream_frames_mb",
            "RAM for each stream's last frame and its answer, kept for GetStreamFrame (the "
            "teaching console follows a robot's stream with it), MiB; beyond it the least "
            "recently updated streams' frames are let go; 0 = none kept",
            [](ServerConfig& c) -> std::uint32_t& { return c.stream_frames_mb; }),
        K::Number<std::uint32_t>(
            "sync_interval_ms",
            "how often to look at the memory's change log for what other processes sharing it "
            "committed, in ms (0 = never); a PostgreSQL memory also wakes every daemon at once on "
            "each commit",
            [](ServerConfig& c) -> std::uint32_t& { return c.sync_interval_ms; }),
        K::Number<std::uint32_t>(
            "shutdown_grace_ms",
            "on SIGTERM/SIGINT, how long calls already running may take to finish before they are "
            "cancelled, in ms (new calls get UNAVAILABLE at once; idle connections do not wait)",
            [](ServerConfig& c) -> std::uint32_t& { return c.shutdown_grace_ms; }),
        K::Text(
            "backup_dir", "folder the Backup RPC writes into (empty: the database's folder)",
            [](ServerConfig& c) -> std::string& { return c.backup_dir; }, "a folder"),
        K::Text(
            "tokens_file",
            "file of \"ROLE TOKEN\" lines (roles recognize, manage) that clients must send as "
            "\"authorization: Bearer TOKEN\"; empty: no authorization",
            [](ServerConfig& c) -> std::string& { return c.tokens_file; }, "a file path"),
        K::Text(
            "tls_cert", "TLS certificate chain (PEM) to serve with; empty: plaintext",
            [](ServerConfig& c) -> std::string& { return c.tls_cert; }, "a file path"),
        K::Text(
            "tls_key", "private key (PEM) of tls_cert",
            [](ServerConfig& c) -> std::string& { return c.tls_key; }, "a file path"),
        K::Text(
            "tls_client_ca",
            "CA (PEM) that client certificates must be signed by (mutual TLS); empty: no client "
            "certificates",
            [](ServerConfig& c) -> std::string& { return c.tls_client_ca; }, "a file path"),
    };
    keys.insert(keys.end(), tail.begin(), tail.end());
    return keys;
  }();
  return options;
}

}  // namespace orthonet::config
