#include "daemon/config.h"

#include "orthonet/storage/memory_store.h"

#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

#include "orthonet/core/encoders/encoder_defaults.h"
#include "orthonet/core/encoders/view_renderer.h"
#include "orthonet/core/status_macros.h"

namespace orthonet {
namespace {

// One key of the table: how to set it from text, how to print it, and what --help and
// docs/configuration.md say of it.
struct Option {
  const char* key;
  std::string help;
  std::string values;  // what the value may be ("number from 1 to 256", "chi2, js, l2 or cosine")
  std::function<Status(ServerConfig&, const std::string&)> set;
  std::function<std::string(const ServerConfig&)> get;
};

// Where a key's value lives in the config (keys reach into nested settings).
template <typename T>
using Field = T& (*)(ServerConfig&);

template <typename T>
const T& Read(Field<T> field, const ServerConfig& c) {
  return field(const_cast<ServerConfig&>(c));  // the field is only read
}

template <typename T>
std::string Str(const T& v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

template <typename T>
Status ParseNumber(const std::string& key, const std::string& text, T& out) {
  std::istringstream is(text);
  T value{};
  // A leading '-' would wrap around for unsigned types instead of failing.
  if (text.empty() || text[0] == '-' || !(is >> value) || !is.eof() || value < T{}) {
    return InvalidArgument("'" + key + "' needs a non-negative number, got '" + text + "'");
  }
  out = value;
  return Status::Ok();
}

template <typename T>
std::string RangeText(T min, T max) {
  if (max == std::numeric_limits<T>::max()) {
    return min == T{} ? "a number >= 0" : "a number >= " + Str(min);
  }
  return min == T{} ? "a number from 0 to " + Str(max)
                    : "a number from " + Str(min) + " to " + Str(max);
}

template <typename T>
Status CheckRange(const char* key, T value, T min, T max) {
  if (value >= min && value <= max) return Status::Ok();
  const std::string k = key;
  if (max == std::numeric_limits<T>::max()) {
    return InvalidArgument(k + " must be at least " + Str(min));
  }
  if (min == T{}) return InvalidArgument(k + " must be at most " + Str(max));
  return InvalidArgument(k + " must be between " + Str(min) + " and " + Str(max));
}

// A non-negative number in [min, max].
template <typename T>
Option Number(const char* key, std::string help, Field<T> field, T min = T{},
              T max = std::numeric_limits<T>::max()) {
  return {key, std::move(help), RangeText(min, max),
          [=](ServerConfig& c, const std::string& text) {
            T value{};
            ORTHONET_RETURN_IF_ERROR(ParseNumber(key, text, value));
            ORTHONET_RETURN_IF_ERROR(CheckRange(key, value, min, max));
            field(c) = value;
            return Status::Ok();
          },
          [=](const ServerConfig& c) { return Str(Read(field, c)); }};
}

// A number whose range core checks (with core's message).
template <typename T>
Option CheckedNumber(const char* key, std::string help, Field<T> field, std::string values,
                     Status (*check)(T, const std::string&)) {
  return {key, std::move(help), std::move(values),
          [=](ServerConfig& c, const std::string& text) {
            T value{};
            ORTHONET_RETURN_IF_ERROR(ParseNumber(key, text, value));
            ORTHONET_RETURN_IF_ERROR(check(value, key));
            field(c) = value;
            return Status::Ok();
          },
          [=](const ServerConfig& c) { return Str(Read(field, c)); }};
}

Option Bool(const char* key, std::string help, Field<bool> field) {
  return {key, std::move(help), "true or false",
          [=](ServerConfig& c, const std::string& text) {
            if (text != "true" && text != "false") {
              return InvalidArgument(std::string(key) + " must be true or false");
            }
            field(c) = text == "true";
            return Status::Ok();
          },
          [=](const ServerConfig& c) { return std::string(Read(field, c) ? "true" : "false"); }};
}

Option Text(const char* key, std::string help, Field<std::string> field,
            std::string values = "text") {
  return {key, std::move(help), std::move(values),
          [=](ServerConfig& c, const std::string& text) {
            field(c) = text;
            return Status::Ok();
          },
          [=](const ServerConfig& c) { return Read(field, c); }};
}

// One of a fixed set of words, kept as text (the log level, the encoder's name).
Option Word(const char* key, std::string help, Field<std::string> field,
            std::vector<std::string> words, std::string values) {
  return {key, std::move(help), values,
          [=](ServerConfig& c, const std::string& text) {
            for (const std::string& w : words) {
              if (text == w) {
                field(c) = text;
                return Status::Ok();
              }
            }
            return InvalidArgument(std::string(key) + " must be " + values);
          },
          [=](const ServerConfig& c) { return Read(field, c); }};
}

// An enum: parse gives its value or the error a person reads; name prints it.
template <typename E>
using EnumParse = std::function<StatusOr<E>(const std::string&)>;
template <typename E>
using EnumName = std::function<std::string(E)>;

// The parse of a core enum whose parser answers std::optional: "KEY must be VALUES" otherwise.
template <typename E, typename F>
EnumParse<E> OrSay(const char* key, const std::string& values, F parse) {
  return [=](const std::string& text) -> StatusOr<E> {
    std::optional<E> v = parse(text);
    if (!v) return InvalidArgument(std::string(key) + " must be " + values);
    return *v;
  };
}

template <typename E>
Option Enum(const char* key, std::string help, Field<E> field, std::string values,
            EnumParse<E> parse, EnumName<E> name) {
  return {key, std::move(help), std::move(values),
          [=](ServerConfig& c, const std::string& text) {
            ORTHONET_ASSIGN_OR_RETURN(field(c), parse(text));
            return Status::Ok();
          },
          [=](const ServerConfig& c) { return name(Read(field, c)); }};
}

// "auto" (unset: the encoder's default) or a value parsed by `parse`.
template <typename T>
Option Auto(const char* key, std::string help, Field<std::optional<T>> field, std::string values,
            EnumParse<T> parse, EnumName<T> name) {
  return {key, std::move(help), "auto or " + values,
          [=](ServerConfig& c, const std::string& text) {
            if (text == "auto") {
              field(c).reset();
              return Status::Ok();
            }
            ORTHONET_ASSIGN_OR_RETURN(field(c), parse(text));
            return Status::Ok();
          },
          [=](const ServerConfig& c) {
            const std::optional<T>& v = Read(field, c);
            return v ? name(*v) : std::string("auto");
          }};
}

template <typename T>
EnumParse<T> NumberAtLeast(const char* key, T min) {
  return [=](const std::string& text) -> StatusOr<T> {
    T value{};
    ORTHONET_RETURN_IF_ERROR(ParseNumber(key, text, value));
    if (value < min) {
      return InvalidArgument(std::string(key) + " must be at least " + Str(min) + " (or auto)");
    }
    return value;
  };
}

const std::vector<Option>& Options() {
  static const std::vector<Option> options = {
      Text(
          "listen", "address to serve on: host:port, or unix:/path/to.sock",
          [](ServerConfig& c) -> std::string& { return c.listen; }, "host:port or unix:PATH"),
      Text(
          "database",
          "where the learned memory lives: an SQLite file (created if missing), or a PostgreSQL "
          "database shared by a fleet of daemons, postgresql://USER@HOST:PORT/DATABASE (a libpq "
          "URI; put the password in ~/.pgpass or PGPASSFILE, or PGPASSWORD, not in the URI)",
          [](ServerConfig& c) -> std::string& { return c.database; },
          "a file path or postgresql:// URI"),
      Bool("read_only",
           "true: serve an existing memory without ever writing the file (Recognize and the read "
           "RPCs work; Teach, Correct and every change get FAILED_PRECONDITION)",
           [](ServerConfig& c) -> bool& { return c.read_only; }),
      Word(
          "log_level", "what is logged: one line per RPC at info",
          [](ServerConfig& c) -> std::string& { return c.log_level; },
          {"trace", "debug", "info", "warn", "error", "off"},
          "trace, debug, info, warn, error or off"),
      Word(
          "encoder",
          "descriptor: cnn (OrthographicNet, needs the model: see cnn_model), good (weight-free "
          "GOOD, no model file) or vfh (PCL's VFH, an evaluation baseline)",
          [](ServerConfig& c) -> std::string& { return c.encoder.kind; }, {"cnn", "good", "vfh"},
          "cnn, good or vfh"),
      Number<int>(
          "good_bins",
          "GOOD histogram bins per side, 1 to 64, checked when GOOD is the encoder (descriptor "
          "size 3*n*n)",
          [](ServerConfig& c) -> int& { return c.encoder.good.bins; }),
      Number<float>("good_threshold", "GOOD sign threshold, cloud units",
                    [](ServerConfig& c) -> float& { return c.encoder.good.sign_threshold; }),
      Number<float>("good_margin", "GOOD grid margin added to the largest box edge, cloud units",
                    [](ServerConfig& c) -> float& { return c.encoder.good.margin; }),
      Enum<GoodSignRule>(
          "good_sign_rule", "per-axis (rotation invariant) or author (PCL PR #1907)",
          [](ServerConfig& c) -> GoodSignRule& { return c.encoder.good.sign_rule; },
          "per-axis or author", ParseGoodSignRule,
          [](GoodSignRule r) {
            return std::string(r == GoodSignRule::kAuthor ? "author" : "per-axis");
          }),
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
      Text(
          "cnn_feature_output",
          "name of the model's feature output (a spatial map is averaged over its positions)",
          [](ServerConfig& c) -> std::string& { return c.encoder.cnn.feature_output; },
          "an output name"),
      Number<std::size_t>(
          "cnn_feature_dim", "size of that output",
          [](ServerConfig& c) -> std::size_t& { return c.encoder.cnn.feature_dim; }),
      Number<int>("cnn_input", "projection image side = network input, pixels",
                  [](ServerConfig& c) -> int& { return c.encoder.cnn.render.resolution; }),
      Enum<ImageKind>(
          "cnn_image", "projection image (density: the best measured)",
          [](ServerConfig& c) -> ImageKind& { return c.encoder.cnn.render.kind; },
          "density, depth, occupancy, composite or shaded", ParseImageKind,
          [](ImageKind k) { return std::string(ImageKindName(k)); }),
      CheckedNumber<int>(
          "cnn_normal_neighbours",
          "shaded images: the nearest points whose spread gives each point's normal",
          [](ServerConfig& c) -> int& { return c.encoder.cnn.render.normal_neighbours; },
          "a number from " + Str(kMinNormalNeighbours) + " to " + Str(kMaxNormalNeighbours),
          CheckNormalNeighbours),
      Number<float>("cnn_splat", "point disc radius, fraction of the image side",
                    [](ServerConfig& c) -> float& { return c.encoder.cnn.render.splat_radius; }),
      CheckedNumber<float>(
          "cnn_margin", "blank border on each side of the object, fraction of the image side",
          [](ServerConfig& c) -> float& { return c.encoder.cnn.render.margin; },
          "a number from 0 to " + Str(kMaxMargin), CheckMargin),
      Bool("cnn_invert", "true: white background (default), false: black",
           [](ServerConfig& c) -> bool& { return c.encoder.cnn.render.invert; }),
      Enum<Pooling>(
          "cnn_pooling", "view pooling: concat (best measured), max (the paper's) or avg",
          [](ServerConfig& c) -> Pooling& { return c.encoder.cnn.pooling; }, "concat, max or avg",
          ParsePooling, [](Pooling p) { return std::string(PoolingName(p)); }),
      Number<int>("cnn_threads", "OpenCV DNN threads; 0 = OpenCV's default (all cores)",
                  [](ServerConfig& c) -> int& { return c.encoder.cnn.threads; }),
      Number<std::uint32_t>(
          "cnn_batch_objects",
          "most objects (3 images each) in one CNN batch, gathered from concurrent requests (run "
          "in forwards of 1, 2, 4 or 8 objects); 0 = no cross-request batching",
          [](ServerConfig& c) -> std::uint32_t& { return c.cnn_batch_objects; }),
      Number<std::uint32_t>(
          "cnn_batch_wait_us",
          "how long a CNN batch may wait for requests on their way (still being decoded, or from "
          "the clients that were there when the last batch ended), in us; not for a lone client; "
          "0 = batch only what is already waiting",
          [](ServerConfig& c) -> std::uint32_t& { return c.cnn_batch_wait_us; }),
      Number<std::uint32_t>(
          "cnn_queue_objects",
          "most objects waiting for the CNN (a Recognize is one, a Teach one per view and stored "
          "frame: 4 per view with stored_frames = all-signs, 3 for a Correct of a recent view); a "
          "request that would exceed it gets RESOURCE_EXHAUSTED, one larger than it is admitted "
          "only when none is waiting",
          [](ServerConfig& c) -> std::uint32_t& { return c.cnn_queue_objects; }),
      Enum<DistanceKind>(
          "distance", "nearest-neighbour distance (chi2: the paper's)",
          [](ServerConfig& c) -> DistanceKind& { return c.distance; }, "chi2, js, l2 or cosine",
          OrSay<DistanceKind>("distance", "chi2, js, l2 or cosine",
                              [](const std::string& t) { return ParseDistance(t); }),
          [](DistanceKind d) { return std::string(DistanceName(d)); }),
      Auto<std::uint32_t>(
          "neighbours",
          "1 = the nearest view decides (paper); k > 1 = the k nearest views decide, by "
          "vote_rule; auto = the encoder's measured best (cnn " +
              Str(kCnnDefaults.rule.neighbours) + ", good " + Str(kGoodDefaults.rule.neighbours) +
              ", vfh " + Str(kVfhDefaults.rule.neighbours) + ")",
          [](ServerConfig& c) -> std::optional<std::uint32_t>& { return c.neighbours; },
          "a number >= 1", NumberAtLeast<std::uint32_t>("neighbours", 1),
          [](std::uint32_t k) { return Str(k); }),
      Auto<VoteRule>(
          "vote_rule",
          "with neighbours > 1: majority (the k nearest views vote) or local-mean (the category "
          "whose own k nearest views are nearest on average); auto = the encoder's (cnn " +
              std::string(VoteRuleName(kCnnDefaults.rule.vote)) + ", good " +
              VoteRuleName(kGoodDefaults.rule.vote) + ", vfh " +
              VoteRuleName(kVfhDefaults.rule.vote) + ")",
          [](ServerConfig& c) -> std::optional<VoteRule>& { return c.vote_rule; },
          "majority or local-mean", ParseVoteRule,
          [](VoteRule r) { return std::string(VoteRuleName(r)); }),
      Auto<StoredFrames>(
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
      Auto<float>(
          "unknown_distance",
          "without unknown_calibration (or before it can calibrate): answer \"unknown\" when "
          "the nearest view is farther; 0 = never; auto = the encoder's "
          "calibrated default (good " +
              Str(kGoodUnknownDistance) + "; cnn with chi2 and max pooling " +
              Str(CnnUnknownDistance(Pooling::kMax)) + ", avg " +
              Str(CnnUnknownDistance(Pooling::kAvg)) + ", concat " +
              Str(CnnUnknownDistance(Pooling::kConcat)) + "; vfh " + Str(kVfhUnknownDistance) + ")",
          [](ServerConfig& c) -> std::optional<float>& { return c.unknown_distance; },
          "a number >= 0",
          [](const std::string& t) -> StatusOr<float> {
            float d = 0;
            ORTHONET_RETURN_IF_ERROR(ParseNumber("unknown_distance", t, d));
            return d;
          },
          [](float d) { return Str(d); }),
      Bool("unknown_calibration",
           "true: \"unknown\" is decided by the memory's own calibration (an answer's distance "
           "over its category's typical distance between its own views, against a quantile of "
           "the stored views' own; refreshed as views come and go), with unknown_distance only "
           "until some category has two views; false: by unknown_distance alone",
           [](ServerConfig& c) -> bool& { return c.unknown_calibration; }),
      Number<double>(
          "unknown_quantile",
          "with unknown_calibration: objects like the taught ones answered unknown are about "
          "1 - this",
          [](ServerConfig& c) -> double& { return c.open_set.quantile; }, 0.5, 1.0),
      Enum<ClassifierMode>(
          "classifier",
          "who answers Recognize: memory (the instance memory alone), head (the trained head, "
          "TrainClassifier, for the categories it was trained on and the memory for the others; "
          "Recognize fails while there is no head) or auto (head once there is one, else memory)",
          [](ServerConfig& c) -> ClassifierMode& { return c.classifier; }, "memory, head or auto",
          ParseClassifierMode, [](ClassifierMode m) { return std::string(ClassifierModeName(m)); }),
      Number<std::uint32_t>(
          "classifier_threads",
          "threads of the classifier head's training and predictions (training runs beside "
          "recognition: 1 leaves the other core to it)",
          [](ServerConfig& c) -> std::uint32_t& { return c.classifier_threads; }, 1u, 256u),
      Enum<DescriptorPrecision>(
          "memory_precision",
          "descriptors in RAM: float16 (half the RAM, faster scans; queries are rounded alike) "
          "or float32; the database keeps float32 either way",
          [](ServerConfig& c) -> DescriptorPrecision& { return c.memory_precision; },
          "float16 or float32",
          OrSay<DescriptorPrecision>("memory_precision", "float32 or float16",
                                     [](const std::string& t) { return ParsePrecision(t); }),
          [](DescriptorPrecision p) { return std::string(PrecisionName(p)); }),
      Number<std::uint32_t>(
          "search_threads",
          "threads of one nearest-view scan when the memory is large (over ~1.6k descriptors of "
          "1280 values: views x stored frames); 0 = one per hardware thread",
          [](ServerConfig& c) -> std::uint32_t& { return c.search_threads; }, 0u, 256u),
      Enum<SearchIndex>(
          "search_index",
          "exact (every query against every stored view) or clusters (an inverted file of about "
          "sqrt(descriptors) lists, built at start-up and at each reload once the memory holds "
          "20000 descriptors, views x stored frames: approximate, for very large memories)",
          [](ServerConfig& c) -> SearchIndex& { return c.search_index; }, "exact or clusters",
          OrSay<SearchIndex>("search_index", "exact or clusters",
                             [](const std::string& t) { return ParseSearchIndex(t); }),
          [](SearchIndex i) { return std::string(SearchIndexName(i)); }),
      Number<std::uint32_t>(
          "index_probe", "lists of the cluster index a query scans (search_index = clusters)",
          [](ServerConfig& c) -> std::uint32_t& { return c.index_probe; }, 1u, 65536u),
      Number<std::size_t>(
          "cleanup_max_points",
          "a view with more points is voxel-downsampled (pcl::VoxelGrid) to about this many "
          "before its frame; 0 = never",
          [](ServerConfig& c) -> std::size_t& { return c.cleanup.max_points; }, std::size_t{0},
          std::size_t{10'000'000}),
      Number<std::size_t>(
          "cleanup_outlier_neighbours",
          "statistical outlier removal (pcl::StatisticalOutlierRemoval): neighbours a point's "
          "mean distance is taken over; 0 = off",
          [](ServerConfig& c) -> std::size_t& { return c.cleanup.outlier_neighbours; },
          std::size_t{0}, std::size_t{256}),
      Number<double>(
          "cleanup_outlier_stddev",
          "statistical outlier removal drops a point whose mean neighbour distance exceeds the "
          "cloud's mean by this many standard deviations",
          [](ServerConfig& c) -> double& { return c.cleanup.outlier_stddev; }, 0.1, 100.0),
      Number<double>(
          "cleanup_cluster_tolerance",
          "Euclidean clusters (pcl::EuclideanClusterExtraction) this many median point spacings "
          "apart are separate; the largest is kept with every cluster of at least "
          "cleanup_cluster_keep_fraction of its size (stray background points of a segmentation "
          "mask go); 0 = off",
          [](ServerConfig& c) -> double& { return c.cleanup.cluster_tolerance; }, 0.0, 1000.0),
      Number<double>(
          "cleanup_cluster_keep_fraction",
          "a cluster this large relative to the largest is part of the object",
          [](ServerConfig& c) -> double& { return c.cleanup.cluster_keep_fraction; }, 0.0, 1.0),
      Number<double>(
          "cleanup_smoothing_radius",
          "moving least squares (pcl::MovingLeastSquares): every point moves onto the surface "
          "fitted to its neighbours within this many median point spacings (a depth sensor's "
          "noise); the memory's fingerprint names it, so changing it needs --reencode; 0 = off",
          [](ServerConfig& c) -> double& { return c.cleanup.smoothing_radius; }, 0.0, 100.0),
      Number<std::size_t>(
          "scene_max_points",
          "RecognizeScene refuses larger scenes (points, NaNs of an organized cloud included)",
          [](ServerConfig& c) -> std::size_t& { return c.scene.max_points; }, std::size_t{1}),
      Number<float>(
          "scene_plane_voxel",
          "leaf of the voxel grid (pcl::VoxelGrid) the support plane is fitted on, cloud units",
          [](ServerConfig& c) -> float& { return c.scene.plane_voxel; }, 1e-6f, 1e6f),
      Number<float>(
          "scene_plane_distance",
          "RANSAC (pcl::SACSegmentation): a point this close to a plane is one of its inliers",
          [](ServerConfig& c) -> float& { return c.scene.plane_distance; }, 1e-6f, 1e6f),
      Number<std::uint32_t>(
          "scene_plane_iterations", "RANSAC tries for the support plane",
          [](ServerConfig& c) -> std::uint32_t& { return c.scene.plane_iterations; }, 1u,
          1'000'000u),
      Number<std::size_t>(
          "scene_min_plane_points",
          "a support plane has at least this many voxel-grid inliers; else the scene is refused "
          "(FAILED_PRECONDITION)",
          [](ServerConfig& c) -> std::size_t& { return c.scene.min_plane_points; }, std::size_t{3}),
      Number<float>(
          "scene_min_height",
          "object points lie at least this high above the support plane (below: the table and "
          "its noise)",
          [](ServerConfig& c) -> float& { return c.scene.min_height; }),
      Number<float>("scene_max_height",
                    "object points lie at most this high above the support plane",
                    [](ServerConfig& c) -> float& { return c.scene.max_height; }),
      Number<float>(
          "scene_cluster_tolerance",
          "points of one object are at most this far from a neighbour (organized clouds: adjacent "
          "pixels, scaled by depth^2 beyond 1 unit, as depth noise grows)",
          [](ServerConfig& c) -> float& { return c.scene.cluster_tolerance; }, 1e-6f, 1e6f),
      Number<float>(
          "scene_merge_occluded",
          "organized scenes: the parts of an object seen on both sides of a nearer one (or a "
          "bowl's walls) are merged when at most this far apart, their tops level; 0 = off",
          [](ServerConfig& c) -> float& { return c.scene.merge_occluded; }, 0.0f, 10.0f),
      Bool("scene_split_stacked",
           "a cluster with a level surface well below its top (a box standing on a box) is cut "
           "above that surface",
           [](ServerConfig& c) -> bool& { return c.scene.split_stacked; }),
      Number<std::size_t>(
          "scene_min_object_points", "a scene object has at least this many points",
          [](ServerConfig& c) -> std::size_t& { return c.scene.min_object_points; }),
      Number<std::size_t>(
          "scene_max_object_points", "a scene object has at most this many points",
          [](ServerConfig& c) -> std::size_t& { return c.scene.max_object_points; }),
      Number<float>("scene_min_object_size",
                    "a scene object's bounding box diagonal is at least this, cloud units",
                    [](ServerConfig& c) -> float& { return c.scene.min_object_size; }),
      Number<float>("scene_max_object_size",
                    "a scene object's bounding box diagonal is at most this, cloud units",
                    [](ServerConfig& c) -> float& { return c.scene.max_object_size; }),
      Number<std::size_t>(
          "scene_max_objects",
          "RecognizeScene recognizes at most this many objects per scene, the largest first",
          [](ServerConfig& c) -> std::size_t& { return c.scene.max_objects; }, std::size_t{1},
          std::size_t{256}),
      Number<std::size_t>("min_points", "fewest points accepted per view",
                          [](ServerConfig& c) -> std::size_t& { return c.limits.min_points; }),
      Number<std::size_t>("max_points", "most points accepted per view",
                          [](ServerConfig& c) -> std::size_t& { return c.limits.max_points; }),
      Number<std::uint32_t>(
          "max_views_per_request", "most views in one Teach",
          [](ServerConfig& c) -> std::uint32_t& { return c.max_views_per_request; }, 1u),
      Number<std::uint32_t>("max_message_bytes", "largest request accepted, bytes",
                            [](ServerConfig& c) -> std::uint32_t& { return c.max_message_bytes; }),
      Number<std::uint32_t>(
          "max_rpc_threads",
          "most RPCs handled at once; beyond it new calls get RESOURCE_EXHAUSTED (0 = no limit)",
          [](ServerConfig& c) -> std::uint32_t& { return c.max_rpc_threads; }),
      Number<std::uint32_t>("recent_views",
                            "how many recent Recognize views Correct can refer to by view_id",
                            [](ServerConfig& c) -> std::uint32_t& { return c.recent_views; }),
      Number<std::uint32_t>(
          "recent_views_ttl_seconds", "how long a recent view stays available to Correct",
          [](ServerConfig& c) -> std::uint32_t& { return c.recent_views_ttl_seconds; }),
      Number<std::uint32_t>(
          "sync_interval_ms",
          "how often to look at the memory's change log for what other processes sharing it "
          "committed, in ms (0 = never); a PostgreSQL memory also wakes every daemon at once on "
          "each commit",
          [](ServerConfig& c) -> std::uint32_t& { return c.sync_interval_ms; }),
      Number<std::uint32_t>(
          "shutdown_grace_ms",
          "on SIGTERM/SIGINT, how long calls already running may take to finish before they are "
          "cancelled, in ms (new calls get UNAVAILABLE at once; idle connections do not wait)",
          [](ServerConfig& c) -> std::uint32_t& { return c.shutdown_grace_ms; }),
      Text(
          "backup_dir", "folder the Backup RPC writes into (empty: the database's folder)",
          [](ServerConfig& c) -> std::string& { return c.backup_dir; }, "a folder"),
      Text(
          "tokens_file",
          "file of \"ROLE TOKEN\" lines (roles recognize, manage) that clients must send as "
          "\"authorization: Bearer TOKEN\"; empty: no authorization",
          [](ServerConfig& c) -> std::string& { return c.tokens_file; }, "a file path"),
      Text(
          "tls_cert", "TLS certificate chain (PEM) to serve with; empty: plaintext",
          [](ServerConfig& c) -> std::string& { return c.tls_cert; }, "a file path"),
      Text(
          "tls_key", "private key (PEM) of tls_cert",
          [](ServerConfig& c) -> std::string& { return c.tls_key; }, "a file path"),
      Text(
          "tls_client_ca",
          "CA (PEM) that client certificates must be signed by (mutual TLS); empty: no client "
          "certificates",
          [](ServerConfig& c) -> std::string& { return c.tls_client_ca; }, "a file path"),
  };
  return options;
}

// A key as a flag: '-' for '_', as --help spells it.
std::string Flag(std::string key) {
  for (char& c : key) c = c == '_' ? '-' : c;
  return key;
}

const Option* FindOption(const std::string& key) {
  for (const Option& o : Options()) {
    if (key == o.key) return &o;
  }
  return nullptr;
}

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

Status ApplyFile(const std::string& path, ServerConfig& config) {
  std::ifstream in(path);
  if (!in) return NotFound("cannot read config file " + path);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    line = Trim(line);
    if (line.empty()) continue;
    const auto eq = line.find('=');
    const std::string where = path + ":" + std::to_string(number) + ": ";
    if (eq == std::string::npos) return InvalidArgument(where + "expected 'key = value'");
    const std::string key = Trim(line.substr(0, eq)), value = Trim(line.substr(eq + 1));
    const Option* o = FindOption(key);
    if (!o) return InvalidArgument(where + "unknown key '" + key + "' (see orthonetd --help)");
    if (Status s = o->set(config, value); !s.ok()) return InvalidArgument(where + s.message());
  }
  return Status::Ok();
}

}  // namespace

StatusOr<CommandLine> ParseCommandLine(int argc, char** argv) {
  CommandLine cl;
  std::vector<std::pair<std::string, std::string>> flags;
  std::string config_path;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      cl.help = true;
      continue;
    }
    if (arg == "--help-markdown") {
      cl.help_markdown = true;
      continue;
    }
    if (arg == "--version") {
      cl.version = true;
      continue;
    }
    if (arg == "--reencode") {
      cl.reencode = true;
      continue;
    }
    if (arg == "--copy-memory") {
      if (i + 2 >= argc) return InvalidArgument("--copy-memory needs FROM and TO");
      cl.copy_memory = {argv[i + 1], argv[i + 2]};
      i += 2;
      continue;
    }
    if (arg.rfind("--", 0) != 0) return InvalidArgument("unexpected argument '" + arg + "'");
    std::string key = arg.substr(2), value;
    if (auto eq = key.find('='); eq != std::string::npos) {
      value = key.substr(eq + 1);
      key.resize(eq);
    } else {
      if (i + 1 >= argc) return InvalidArgument("--" + key + " needs a value");
      value = argv[++i];
    }
    for (char& c : key) c = c == '-' ? '_' : c;
    if (key == "config") {
      config_path = value;
    } else if (!FindOption(key)) {
      return InvalidArgument("unknown option --" + key + " (see orthonetd --help)");
    } else {
      flags.emplace_back(key, value);
    }
  }
  if (!config_path.empty()) {
    ORTHONET_RETURN_IF_ERROR(ApplyFile(config_path, cl.config));
  }
  for (const auto& [key, value] : flags) {
    if (Status s = FindOption(key)->set(cl.config, value); !s.ok()) {
      return InvalidArgument("--" + Flag(key) + ": " + s.message());
    }
  }
  // --help and --version answer whatever else the command line says.
  if (!cl.help && !cl.help_markdown && !cl.version) ORTHONET_RETURN_IF_ERROR(Validate(cl.config));
  return cl;
}

Status Validate(const ServerConfig& c) {
  if (c.limits.min_points > c.limits.max_points) {
    return InvalidArgument("min_points (" + Str(c.limits.min_points) +
                           ") is larger than max_points (" + Str(c.limits.max_points) + ")");
  }
  if (Status s = ValidateSceneOptions(c.scene); !s.ok()) return s;
  if (c.tls_cert.empty() != c.tls_key.empty()) {
    return InvalidArgument("TLS needs both tls_cert and tls_key");
  }
  if (!c.tls_client_ca.empty() && c.tls_cert.empty()) {
    return InvalidArgument("tls_client_ca needs tls_cert and tls_key");
  }
  return Status::Ok();
}

std::string HelpText() {
  std::ostringstream os;
  os << "orthonetd: OrthographicNet object category learning and recognition daemon (gRPC)\n\n"
        "usage: orthonetd [--config FILE] [--KEY VALUE ...]\n\n"
        "Serves orthonet.v1.Recognizer, grpc.health.v1.Health and server reflection. The learned\n"
        "memory lives in an SQLite file or a PostgreSQL database shared by several daemons;\n"
        "every Teach/Correct that returns OK is on disk.\n"
        "Stops cleanly on SIGTERM or SIGINT.\n\n"
        "  --config FILE   read 'key = value' lines from FILE; flags override it\n"
        "  --help          this text\n"
        "  --help-markdown the keys as a Markdown page (docs/configuration.md)\n"
        "  --version       print the version, the encoder's fingerprint and the model's sha256\n"
        "  --reencode      recompute every stored descriptor from the stored raw views with the\n"
        "                  configured encoder (after changing encoder settings), then exit;\n"
        "                  one transaction: all views or none\n"
        "  --copy-memory FROM TO\n"
        "                  copy the whole memory FROM (an SQLite file or postgresql:// URI) into\n"
        "                  the empty memory TO (either kind), check the copy by counts and\n"
        "                  descriptor checksums, then exit; stop the daemons writing FROM first\n\n"
        "keys (as flags: --key value, '-' or '_'), with defaults:\n";
  const ServerConfig defaults;
  for (const Option& o : Options()) {
    os << "  --" << Flag(o.key) << " (default " << o.get(defaults) << "; " << o.values
       << ")\n      " << o.help << "\n";
  }
  return os.str();
}

// A table cell: Markdown would read '|' as a column and '*' as emphasis.
std::string Cell(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|' || c == '*') out += '\\';
    out += c;
  }
  return out;
}

std::string HelpMarkdown() {
  std::ostringstream os;
  os << "<!-- Generated by `orthonetd --help-markdown` from server/daemon/config.cpp; do not edit. "
        "The test configuration_docs_current fails when it is stale. -->\n"
        "# Configuration\n\n"
        "```\northonetd [--config FILE] [--KEY VALUE ...]\n```\n\n"
        "A config file holds one `key = value` per line (`#` starts a comment); every key is also "
        "a flag, `--key value` or `--key=value`, with `-` or `_` (`--good-bins 7` = "
        "`good_bins = 7`). Flags override the file. orthonetd logs the configuration in force at "
        "start-up. It refuses a key it does not know or a value out of range, naming the file and "
        "line or the flag, and keys that contradict each other, naming both. The package's file is "
        "`/etc/orthonet/orthonetd.conf` ([deploy/orthonetd.conf](../deploy/orthonetd.conf)).\n\n"
        "Why the defaults are what they are, with the measurements: "
        "[evaluation.md](evaluation.md#the-defaults-and-what-they-cost); what the daemon does "
        "with them: [operations.md](operations.md).\n\n"
        "| key | default | values | what it does |\n| --- | --- | --- | --- |\n";
  const ServerConfig defaults;
  for (const Option& o : Options()) {
    std::string def = o.get(defaults);
    os << "| `" << o.key << "` | " << (def.empty() ? "(empty)" : "`" + def + "`") << " | "
       << Cell(o.values) << " | " << Cell(o.help) << " |\n";
  }
  return os.str();
}

std::string DescribeConfig(const ServerConfig& config) {
  std::ostringstream os;
  for (const Option& o : Options()) {
    // A password written into the database URI stays out of the log.
    os << o.key << " = "
       << (o.key == std::string_view("database") ? RedactedLocation(o.get(config)) : o.get(config))
       << "\n";
  }
  return os.str();
}

}  // namespace orthonet
