#include "config.h"

#include <charconv>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include "orthonet/core/descriptor_matrix.h"
#include "orthonet/core/instance_memory.h"
#include "orthonet/core/status_macros.h"
#include "orthonet/core/view_renderer.h"

namespace orthonet {
namespace {

using Setter = std::function<Status(ServerConfig&, const std::string&)>;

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

struct Option {
  const char* key;
  const char* help;
  Setter set;
  std::function<std::string(const ServerConfig&)> get;
};

template <typename T>
std::string Str(const T& v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

// A key that also takes "auto" (left unset: the encoder's default); other values go through
// parse(text, value).
template <typename T, typename Parse>
Status ParseAutoOr(const std::string& text, std::optional<T>& out, Parse parse) {
  if (text == "auto") {
    out.reset();
    return Status::Ok();
  }
  T value{};
  ORTHONET_RETURN_IF_ERROR(parse(text, value));
  out = value;
  return Status::Ok();
}

template <typename T, typename Show>
std::string AutoOr(const std::optional<T>& value, Show show) {
  return value ? std::string(show(*value)) : std::string("auto");
}

// A key whose value is taken as it is.
Option StringOption(const char* key, const char* help, std::string ServerConfig::*member) {
  return {key, help,
          [member](ServerConfig& c, const std::string& v) {
            c.*member = v;
            return Status::Ok();
          },
          [member](const ServerConfig& c) { return c.*member; }};
}

const std::vector<Option>& Options() {
  static const std::vector<Option> options = {
      StringOption("listen", "address to serve on: host:port, or unix:/path/to.sock",
                   &ServerConfig::listen),
      StringOption("database", "SQLite file holding the learned memory (created if missing)",
                   &ServerConfig::database),
      {"read_only",
       "true: serve an existing memory without ever writing the file (Recognize and the read "
       "RPCs work; Teach, Correct and every change get FAILED_PRECONDITION)",
       [](ServerConfig& c, const std::string& v) {
         if (v != "true" && v != "false") return InvalidArgument("read_only must be true or false");
         c.read_only = v == "true";
         return Status::Ok();
       },
       [](const ServerConfig& c) { return std::string(c.read_only ? "true" : "false"); }},
      {"log_level", "trace, debug, info, warn, error or off",
       [](ServerConfig& c, const std::string& v) {
         static const char* levels[] = {"trace", "debug", "info", "warn", "error", "off"};
         for (const char* l : levels) {
           if (v == l) {
             c.log_level = v;
             return Status::Ok();
           }
         }
         return InvalidArgument("log_level must be trace, debug, info, warn, error or off");
       },
       [](const ServerConfig& c) { return c.log_level; }},
      {"encoder",
       "descriptor: cnn (OrthographicNet, needs the model: see cnn_model), good (weight-free "
       "GOOD, no model file) or vfh (PCL's VFH, an evaluation baseline)",
       [](ServerConfig& c, const std::string& v) {
         c.encoder.kind = v;
         return Status::Ok();
       },
       [](const ServerConfig& c) { return c.encoder.kind; }},
      {"good_bins", "GOOD histogram bins per side (descriptor size 3*n*n)",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("good_bins", v, c.encoder.good.bins);
       },
       [](const ServerConfig& c) { return Str(c.encoder.good.bins); }},
      {"good_threshold", "GOOD sign threshold, cloud units",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("good_threshold", v, c.encoder.good.sign_threshold);
       },
       [](const ServerConfig& c) { return Str(c.encoder.good.sign_threshold); }},
      {"good_margin", "GOOD grid margin added to the largest box edge, cloud units",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("good_margin", v, c.encoder.good.margin);
       },
       [](const ServerConfig& c) { return Str(c.encoder.good.margin); }},
      {"good_sign_rule", "per-axis (rotation invariant) or author (PCL PR #1907)",
       [](ServerConfig& c, const std::string& v) {
         StatusOr<GoodSignRule> r = ParseGoodSignRule(v);
         if (!r.ok()) return r.status();
         c.encoder.good.sign_rule = *r;
         return Status::Ok();
       },
       [](const ServerConfig& c) {
         return std::string(c.encoder.good.sign_rule == GoodSignRule::kAuthor ? "author"
                                                                              : "per-axis");
       }},
      {"cnn_model",
       "ONNX backbone for encoder = cnn (e.g. MobileNet-v2, 1280-d 'feature' output); auto = "
       "mobilenetv2-12-int8-dequant-f32.onnx from $ORTHONET_MODEL_DIR, else from "
       "share/orthonet/models beside the binary's folder (/usr/share/orthonet/models when "
       "installed from the package, build/share/orthonet/models in the build tree)",
       [](ServerConfig& c, const std::string& v) {
         c.encoder.cnn.model_path = v == "auto" ? std::string() : v;
         return Status::Ok();
       },
       [](const ServerConfig& c) {
         return c.encoder.cnn.model_path.empty() ? std::string("auto") : c.encoder.cnn.model_path;
       }},
      {"cnn_feature_output",
       "name of the model's feature output (a spatial map is averaged over its positions)",
       [](ServerConfig& c, const std::string& v) {
         c.encoder.cnn.feature_output = v;
         return Status::Ok();
       },
       [](const ServerConfig& c) { return c.encoder.cnn.feature_output; }},
      {"cnn_feature_dim", "size of that output",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("cnn_feature_dim", v, c.encoder.cnn.feature_dim);
       },
       [](const ServerConfig& c) { return Str(c.encoder.cnn.feature_dim); }},
      {"cnn_input", "projection image side = network input, pixels",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("cnn_input", v, c.encoder.cnn.render.resolution);
       },
       [](const ServerConfig& c) { return Str(c.encoder.cnn.render.resolution); }},
      {"cnn_image",
       "projection image: density (best measured), depth, occupancy, composite or shaded",
       [](ServerConfig& c, const std::string& v) {
         StatusOr<ImageKind> k = ParseImageKind(v);
         if (!k.ok()) return k.status();
         c.encoder.cnn.render.kind = *k;
         return Status::Ok();
       },
       [](const ServerConfig& c) { return std::string(ImageKindName(c.encoder.cnn.render.kind)); }},
      {"cnn_normal_neighbours",
       "shaded images: the nearest points whose spread gives each point's normal (3 to 1024)",
       [](ServerConfig& c, const std::string& v) {
         int k = 0;
         ORTHONET_RETURN_IF_ERROR(ParseNumber("cnn_normal_neighbours", v, k));
         ORTHONET_RETURN_IF_ERROR(CheckNormalNeighbours(k, "cnn_normal_neighbours"));
         c.encoder.cnn.render.normal_neighbours = k;
         return Status::Ok();
       },
       [](const ServerConfig& c) { return Str(c.encoder.cnn.render.normal_neighbours); }},
      {"cnn_splat", "point disc radius, fraction of the image side",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("cnn_splat", v, c.encoder.cnn.render.splat_radius);
       },
       [](const ServerConfig& c) { return Str(c.encoder.cnn.render.splat_radius); }},
      {"cnn_margin",
       "blank border on each side of the object, fraction of the image side (0 to 0.4)",
       [](ServerConfig& c, const std::string& v) {
         float margin = 0;
         ORTHONET_RETURN_IF_ERROR(ParseNumber("cnn_margin", v, margin));
         ORTHONET_RETURN_IF_ERROR(CheckMargin(margin, "cnn_margin"));
         c.encoder.cnn.render.margin = margin;
         return Status::Ok();
       },
       [](const ServerConfig& c) { return Str(c.encoder.cnn.render.margin); }},
      {"cnn_invert", "true: white background (default), false: black",
       [](ServerConfig& c, const std::string& v) {
         if (v != "true" && v != "false")
           return InvalidArgument("cnn_invert must be true or false");
         c.encoder.cnn.render.invert = v == "true";
         return Status::Ok();
       },
       [](const ServerConfig& c) {
         return std::string(c.encoder.cnn.render.invert ? "true" : "false");
       }},
      {"cnn_pooling", "view pooling: concat (best measured), max (the paper's) or avg",
       [](ServerConfig& c, const std::string& v) {
         StatusOr<Pooling> p = ParsePooling(v);
         if (!p.ok()) return p.status();
         c.encoder.cnn.pooling = *p;
         return Status::Ok();
       },
       [](const ServerConfig& c) { return std::string(PoolingName(c.encoder.cnn.pooling)); }},
      {"cnn_threads", "OpenCV DNN threads; 0 = OpenCV's default (all cores)",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("cnn_threads", v, c.encoder.cnn.threads);
       },
       [](const ServerConfig& c) { return Str(c.encoder.cnn.threads); }},
      {"cnn_batch_objects",
       "most objects (3 images each) in one CNN batch, gathered from concurrent requests (run in "
       "forwards of 1, 2, 4 or 8 objects); "
       "0 = no cross-request batching",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("cnn_batch_objects", v, c.cnn_batch_objects);
       },
       [](const ServerConfig& c) { return Str(c.cnn_batch_objects); }},
      {"cnn_batch_wait_us",
       "how long a CNN batch may wait for requests on their way (still being decoded, or from "
       "the clients that were there when the last batch ended), in us; not for a lone client; "
       "0 = batch only what is already waiting",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("cnn_batch_wait_us", v, c.cnn_batch_wait_us);
       },
       [](const ServerConfig& c) { return Str(c.cnn_batch_wait_us); }},
      {"cnn_queue_objects",
       "most objects waiting for the CNN (a Recognize is one, a Teach one per view and stored "
       "frame: 4 per view with stored_frames = all-signs, 3 for a Correct of a recent view); a "
       "request that would exceed it gets "
       "RESOURCE_EXHAUSTED, one larger than it is admitted only when none is waiting",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("cnn_queue_objects", v, c.cnn_queue_objects);
       },
       [](const ServerConfig& c) { return Str(c.cnn_queue_objects); }},
      {"distance", "nearest-neighbour distance: chi2, js, l2 or cosine",
       [](ServerConfig& c, const std::string& v) {
         if (!ParseDistance(v)) return InvalidArgument("distance must be chi2, js, l2 or cosine");
         c.distance = v;
         return Status::Ok();
       },
       [](const ServerConfig& c) { return c.distance; }},
      {"neighbours",
       "1 = the nearest view decides (paper); k > 1 = the k nearest views decide, by vote_rule; "
       "auto = the encoder's measured best (cnn 3, good and vfh 1)",
       [](ServerConfig& c, const std::string& v) {
         return ParseAutoOr(v, c.neighbours, [](const std::string& t, std::uint32_t& k) {
           ORTHONET_RETURN_IF_ERROR(ParseNumber("neighbours", t, k));
           if (k == 0) return InvalidArgument("neighbours must be at least 1 (or auto)");
           return Status::Ok();
         });
       },
       [](const ServerConfig& c) { return AutoOr(c.neighbours, Str<std::uint32_t>); }},
      {"vote_rule",
       "with neighbours > 1: majority (the k nearest views vote) or local-mean (the category "
       "whose own k nearest views are nearest on average); auto = the encoder's (cnn "
       "local-mean, good and vfh majority)",
       [](ServerConfig& c, const std::string& v) {
         return ParseAutoOr(v, c.vote_rule, [](const std::string& t, VoteRule& rule) {
           StatusOr<VoteRule> r = ParseVoteRule(t);
           if (!r.ok()) return r.status();
           rule = *r;
           return Status::Ok();
         });
       },
       [](const ServerConfig& c) { return AutoOr(c.vote_rule, VoteRuleName); }},
      {"stored_frames",
       "frames each taught view is stored under: object (its own, the paper's) or all-signs "
       "(all four sign choices of its axes, so a query whose sign step went the other way still "
       "matches; 4x the CNN work per taught view and 4x the descriptors); auto = the encoder's "
       "(cnn all-signs, good and vfh object); changing it needs --reencode",
       [](ServerConfig& c, const std::string& v) {
         return ParseAutoOr(v, c.stored_frames, [](const std::string& t, StoredFrames& f) {
           const std::optional<StoredFrames> parsed = ParseStoredFrames(t);
           if (!parsed) return InvalidArgument("stored_frames must be object, all-signs or auto");
           f = *parsed;
           return Status::Ok();
         });
       },
       [](const ServerConfig& c) { return AutoOr(c.stored_frames, StoredFramesName); }},
      {"unknown_distance",
       "answer \"unknown\" when the nearest view is farther; 0 = never; auto = the encoder's "
       "calibrated default (GOOD 0.6; cnn chi2 with max pooling 170, avg 100, concat 620)",
       [](ServerConfig& c, const std::string& v) {
         return ParseAutoOr(v, c.unknown_distance, [](const std::string& t, float& d) {
           return ParseNumber("unknown_distance", t, d);
         });
       },
       [](const ServerConfig& c) { return AutoOr(c.unknown_distance, Str<float>); }},
      {"memory_precision",
       "descriptors in RAM: float16 (half the RAM, faster scans; queries are rounded alike) "
       "or float32; the database keeps float32 either way",
       [](ServerConfig& c, const std::string& v) {
         const std::optional<DescriptorPrecision> p = ParsePrecision(v);
         if (!p) return InvalidArgument("memory_precision must be float32 or float16");
         c.memory_precision = PrecisionName(*p);
         return Status::Ok();
       },
       [](const ServerConfig& c) { return c.memory_precision; }},
      {"search_threads",
       "threads of one nearest-view scan when the memory is large (over ~1.6k descriptors of "
       "1280 values: views x stored frames); 0 = one per hardware thread; at most 256",
       [](ServerConfig& c, const std::string& v) {
         ORTHONET_RETURN_IF_ERROR(ParseNumber("search_threads", v, c.search_threads));
         if (c.search_threads > 256) return InvalidArgument("search_threads must be at most 256");
         return Status::Ok();
       },
       [](const ServerConfig& c) { return Str(c.search_threads); }},
      {"search_index",
       "exact (every query against every stored view) or clusters (an inverted file of about "
       "sqrt(descriptors) lists, built at start-up and at each reload once the memory holds 20000 "
       "descriptors, views x stored frames: approximate, for very large memories; see README)",
       [](ServerConfig& c, const std::string& v) {
         if (!ParseSearchIndex(v)) return InvalidArgument("search_index must be exact or clusters");
         c.search_index = v;
         return Status::Ok();
       },
       [](const ServerConfig& c) { return c.search_index; }},
      {"index_probe", "lists of the cluster index a query scans (search_index = clusters)",
       [](ServerConfig& c, const std::string& v) {
         ORTHONET_RETURN_IF_ERROR(ParseNumber("index_probe", v, c.index_probe));
         if (c.index_probe < 1 || c.index_probe > 65536) {
           return InvalidArgument("index_probe must be between 1 and 65536");
         }
         return Status::Ok();
       },
       [](const ServerConfig& c) { return Str(c.index_probe); }},
      {"min_points", "fewest points accepted per view",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("min_points", v, c.limits.min_points);
       },
       [](const ServerConfig& c) { return Str(c.limits.min_points); }},
      {"max_points", "most points accepted per view",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("max_points", v, c.limits.max_points);
       },
       [](const ServerConfig& c) { return Str(c.limits.max_points); }},
      {"max_views_per_request", "most views in one Teach",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("max_views_per_request", v, c.max_views_per_request);
       },
       [](const ServerConfig& c) { return Str(c.max_views_per_request); }},
      {"max_message_bytes", "largest request accepted, bytes",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("max_message_bytes", v, c.max_message_bytes);
       },
       [](const ServerConfig& c) { return Str(c.max_message_bytes); }},
      {"max_rpc_threads",
       "most RPCs handled at once; beyond it new calls get RESOURCE_EXHAUSTED (0 = no limit)",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("max_rpc_threads", v, c.max_rpc_threads);
       },
       [](const ServerConfig& c) { return Str(c.max_rpc_threads); }},
      {"recent_views", "how many recent Recognize views Correct can refer to by view_id",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("recent_views", v, c.recent_views);
       },
       [](const ServerConfig& c) { return Str(c.recent_views); }},
      {"recent_views_ttl_seconds", "how long a recent view stays available to Correct",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("recent_views_ttl_seconds", v, c.recent_views_ttl_seconds);
       },
       [](const ServerConfig& c) { return Str(c.recent_views_ttl_seconds); }},
      {"sync_interval_ms",
       "how often to pick up what other processes sharing the database committed, in ms "
       "(0 = never)",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("sync_interval_ms", v, c.sync_interval_ms);
       },
       [](const ServerConfig& c) { return Str(c.sync_interval_ms); }},
      {"shutdown_grace_ms",
       "on SIGTERM/SIGINT, how long calls already running may take to finish before they are "
       "cancelled, in ms (new calls get UNAVAILABLE at once; idle connections do not wait)",
       [](ServerConfig& c, const std::string& v) {
         return ParseNumber("shutdown_grace_ms", v, c.shutdown_grace_ms);
       },
       [](const ServerConfig& c) { return Str(c.shutdown_grace_ms); }},
      StringOption("backup_dir", "folder the Backup RPC writes into (empty: the database's folder)",
                   &ServerConfig::backup_dir),
      StringOption(
          "tokens_file",
          "file of \"ROLE TOKEN\" lines (roles recognize, manage) that clients must send as "
          "\"authorization: Bearer TOKEN\"; empty: no authorization",
          &ServerConfig::tokens_file),
      StringOption("tls_cert", "TLS certificate chain (PEM) to serve with; empty: plaintext",
                   &ServerConfig::tls_cert),
      StringOption("tls_key", "private key (PEM) of tls_cert", &ServerConfig::tls_key),
      StringOption(
          "tls_client_ca",
          "CA (PEM) that client certificates must be signed by (mutual TLS); empty: no client "
          "certificates",
          &ServerConfig::tls_client_ca),
  };
  return options;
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
    if (arg == "--version") {
      cl.version = true;
      continue;
    }
    if (arg == "--reencode") {
      cl.reencode = true;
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
      std::string flag = key;  // spelled as --help shows it
      for (char& c : flag) c = c == '_' ? '-' : c;
      return InvalidArgument("--" + flag + ": " + s.message());
    }
  }
  return cl;
}

std::string HelpText() {
  std::ostringstream os;
  os << "orthonetd: OrthographicNet object category learning and recognition daemon (gRPC)\n\n"
        "usage: orthonetd [--config FILE] [--KEY VALUE ...]\n\n"
        "Serves orthonet.v1.Recognizer, grpc.health.v1.Health and server reflection. The learned\n"
        "memory lives in an SQLite file; every Teach/Correct that returns OK is on disk.\n"
        "Stops cleanly on SIGTERM or SIGINT.\n\n"
        "  --config FILE   read 'key = value' lines from FILE; flags override it\n"
        "  --help          this text\n"
        "  --version       print the version, the encoder's fingerprint and the model's sha256\n"
        "  --reencode      recompute every stored descriptor from the stored raw views with the\n"
        "                  configured encoder (after changing encoder settings), then exit;\n"
        "                  one transaction: all views or none\n\n"
        "keys (as flags: --key value, '-' or '_'), with defaults:\n";
  const ServerConfig defaults;
  for (const Option& o : Options()) {
    std::string flag = o.key;
    for (char& c : flag) c = c == '_' ? '-' : c;
    os << "  --" << flag << " (default " << o.get(defaults) << ")\n      " << o.help << "\n";
  }
  return os.str();
}

std::string DescribeConfig(const ServerConfig& config) {
  std::ostringstream os;
  for (const Option& o : Options()) os << o.key << " = " << o.get(config) << "\n";
  return os.str();
}

}  // namespace orthonet
