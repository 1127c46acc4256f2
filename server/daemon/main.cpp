// orthonetd: wires config, storage, core and the gRPC service together.
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <thread>

#include "app/learned_memory.h"
#include "app/log.h"
#include "app/operations.h"
#include "daemon/config.h"
#include "daemon/housekeeping.h"
#include "daemon/model_locator.h"
#include "daemon/signals.h"
#include "daemon/systemd_notify.h"
#include "daemon/tls_credentials.h"
#include "orthonet/core/encoders/batching_encoder.h"
#include "orthonet/core/encoders/colour_cue_encoder.h"
#include "rpc/health_service.h"
#include "rpc/recognizer_service.h"

namespace orthonet {
namespace {

// What both modes need first: the encoder (a bad setting exits 2) and the database (a file that
// cannot be used exits 1).
struct Opened {
  std::unique_ptr<Encoder> encoder;
  std::unique_ptr<MemoryStore> db;
  int exit_code = 0;
};

// "torch (relative difference 1.7e-06 from opencv)": the engine, and how far its features were
// from OpenCV DNN's on the probe images (0 for opencv), for the log and --version.
std::string DescribeEngine(const CnnEncoder& cnn) {
  std::ostringstream os;
  os << CnnEngineName(cnn.engine()) << " (relative difference " << cnn.engine_difference()
     << " from opencv)";
  return os.str();
}

Opened Open(const ServerConfig& config) {
  Opened o;
  StatusOr<std::unique_ptr<Encoder>> encoder = MakeEncoder(config.encoder);
  if (!encoder.ok()) {
    log::Error("configuration: " + encoder.status().message());
    o.exit_code = 2;
    return o;
  }
  if (const auto* cnn = dynamic_cast<const CnnEncoder*>(&ShapeEncoder(**encoder))) {
    log::Info("cnn engine: " + DescribeEngine(*cnn));
    if (!cnn->engine_fallback().empty()) {
      log::Warn("cnn_engine auto runs opencv: " + cnn->engine_fallback());
    }
  }
  StoreOptions db_options;
  db_options.read_only = config.read_only;
  // A read-only memory must exist already: never create it.
  db_options.create = !config.read_only;
  if (config.sync_interval_ms > 0) {
    db_options.change_poll_interval = std::chrono::milliseconds(config.sync_interval_ms);
  }
  StatusOr<std::unique_ptr<MemoryStore>> db = OpenMemoryStore(config.database, db_options);
  if (!db.ok()) {
    log::Error(db.status().message());
    o.exit_code = 1;
    return o;
  }
  o.encoder = std::move(encoder).value();
  o.db = std::move(db).value();
  return o;
}

// --copy-memory FROM TO.
int CopyMemoryBetween(const std::string& from, const std::string& to) {
  StatusOr<MemoryDigest> copied = Operations::CopyBetween(from, to);
  if (copied.ok()) return 0;
  log::Error("--copy-memory: " + copied.status().message());
  return 1;
}

// --reencode.
int Reencode(const ServerConfig& config) {
  Opened opened = Open(config);
  if (opened.exit_code != 0) return opened.exit_code;
  StatusOr<std::uint64_t> n = Operations::Reencode(config, *opened.encoder, *opened.db);
  if (n.ok()) return 0;
  log::Error(n.status().message());
  return 1;
}

// Health turns NOT_SERVING and new orthonet calls get UNAVAILABLE; the calls already running get
// `grace` to finish (a Teach in progress commits and its OK goes out). gRPC's own Shutdown would
// also wait its whole deadline for clients that merely keep a channel open (robots do), so it is
// called only once our handlers are done, with a short deadline for what gRPC itself still sends
// (a health Watch's NOT_SERVING, a reflection answer); then it cancels and closes the rest.
void StopServing(grpc::Server& server, HealthService& health, RecognizerServiceImpl& service,
                 std::chrono::milliseconds grace) {
  health.Shutdown();
  service.StopAccepting();
  const std::size_t running = service.handlers_running();
  const auto t0 = std::chrono::steady_clock::now();
  if (service.WaitForHandlers(t0 + grace)) {
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    log::Info("the " + std::to_string(running) + " calls in progress finished after " +
              std::to_string(static_cast<int>(ms)) + " ms; closing connections");
  } else {
    log::Warn(std::to_string(service.handlers_running()) + " calls still running after " +
              std::to_string(grace.count()) + " ms (shutdown_grace_ms); cancelling them");
  }
  // Health Watch streams send NOT_SERVING and end on their own; give them a moment to.
  health.WaitWatchersDone(std::chrono::steady_clock::now() + std::chrono::seconds(1));
  server.Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(200));
}

int Run(const ServerConfig& config) {
  Opened opened = Open(config);
  if (opened.exit_code != 0) return opened.exit_code;
  Encoder* encoder = opened.encoder.get();
  MemoryStore* db = opened.db.get();
  const StoredFrames frames = ResolveStoredFrames(config, *encoder);
  log::Info("database " + RedactedLocation(config.database) + " (schema " +
            std::to_string(db->schema_version()) + "), encoder " + encoder->fingerprint() +
            ", taught views stored under " +
            (frames == StoredFrames::kAllSigns ? "all four sign choices of their frame"
                                               : "their own frame"));
  if (db->read_only()) {
    log::Warn("read_only = true: " + RedactedLocation(config.database) +
              " is served read-only; Teach, Correct and every change are refused");
  }
  if (db->immutable()) {
    log::Warn(RedactedLocation(config.database) +
              " is read as immutable (this user may not write its folder, so SQLite cannot keep "
              "its -shm index): the file must not change while orthonetd serves it");
  }

  AccessControl access;
  if (!config.tokens_file.empty()) {
    StatusOr<AccessControl> a = AccessControl::FromTokensFile(config.tokens_file);
    if (!a.ok()) {
      log::Error("configuration: " + a.status().message());
      return 2;
    }
    access = std::move(a).value();
    log::Info("authorization on: " + std::to_string(access.tokens()) + " tokens from " +
              config.tokens_file);
  }
  StatusOr<std::shared_ptr<grpc::ServerCredentials>> credentials = ServerCredentials(config);
  if (!credentials.ok()) {
    log::Error("configuration: " + credentials.status().message());
    return 2;
  }
  // Concurrent requests share the CNN through one queue (a batch per forward); the cheap
  // encoders run in the request threads.
  std::unique_ptr<BatchingEncoder> batching;
  if (config.encoder.kind == "cnn" && config.cnn_batch_objects > 0) {
    const BatchingOptions options{.max_batch_objects = config.cnn_batch_objects,
                                  .max_wait = std::chrono::microseconds(config.cnn_batch_wait_us),
                                  .max_queued_objects = config.cnn_queue_objects};
    if (Status s = options.Validate(); !s.ok()) {
      log::Error("configuration: " + s.message());
      return 2;
    }
    batching = std::make_unique<BatchingEncoder>(*encoder, options);
    log::Info("CNN batching: up to " + std::to_string(config.cnn_batch_objects) +
              " objects per batch, " + std::to_string(config.cnn_queue_objects) + " may wait");
  }
  // The networks for every chunk size a batch or a request can need are planned on their own
  // thread, beside the memory's loading and the first requests (which wait at most for the one
  // being planned, as they would at its first use), so start-up does not wait for them. A
  // daemon stopped meanwhile (the thread's destructor asks it to stop) waits only for the
  // network being planned then, not for the others.
  const std::size_t largest_batch =
      std::max<std::size_t>(config.cnn_batch_objects, config.max_views_per_request);
  std::jthread warm_up;
  if (config.encoder.kind == "cnn") {
    warm_up = std::jthread([encoder, largest_batch](std::stop_token stop) {
      const auto start = std::chrono::steady_clock::now();
      Status s = Status::Ok();
      try {
        s = encoder->WarmUp(largest_batch, stop);
      } catch (const std::exception& e) {
        s = Internal(e.what());
      }
      if (s.code() == StatusCode::kCancelled) {
        log::Info("CNN warm-up " + s.message() + ": the daemon is stopping");
        return;
      }
      if (!s.ok()) {
        log::Warn("CNN warm-up failed (each batch size is planned at its first use): " +
                  s.message());
        return;
      }
      log::Info("CNN networks planned in " +
                std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(
                                   std::chrono::steady_clock::now() - start)
                                   .count()) +
                " ms");
    });
  }
  RecognizerServiceImpl service(config, batching ? *batching : *encoder, batching.get(), *db,
                                std::move(access));
  HealthService health;  // NOT_SERVING until the memory is loaded
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(config.listen, *credentials, &port);
  // gRPC sets SO_REUSEPORT by default: a second orthonetd on the same address (another memory)
  // would then start, and the kernel would hand each connection to one of the two. Off, the
  // second one is refused with "address in use".
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.SetMaxReceiveMessageSize(static_cast<int>(config.max_message_bytes));
  grpc::ResourceQuota quota("orthonetd");
  if (config.max_rpc_threads > 0) {
    quota.SetMaxThreads(static_cast<int>(config.max_rpc_threads));
    builder.SetResourceQuota(quota);
  }
  builder.RegisterService(&service);
  builder.RegisterService(&health);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server) {
    log::Error("cannot listen on " + config.listen + " (address in use or not allowed?)");
    return 1;
  }
  log::Info("listening on " + config.listen +
            (port > 0 ? " (port " + std::to_string(port) + ")" : ""));

  // Load the memory while health says NOT_SERVING; RPCs meanwhile answer UNAVAILABLE.
  const auto t0 = std::chrono::steady_clock::now();
  SearchOptions search;
  search.precision = config.memory_precision;
  search.threads = config.search_threads;
  search.index = config.search_index;
  search.index_probe = config.index_probe;
  StatusOr<std::unique_ptr<LearnedMemory>> memory = LearnedMemory::Load(
      *db, *encoder, frames, config.cleanup, config.frame, config.distance, search,
      config.unknown_calibration ? std::optional(config.open_set) : std::nullopt,
      config.classifier_threads);
  if (!memory.ok()) {
    log::Error(memory.status().message());
    health.Shutdown();
    server->Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(200));
    return 1;
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const MemoryCounts counts = (*memory)->Counts();
  log::Info("memory loaded: " + std::to_string(counts.categories) + " categories, " +
            std::to_string(counts.views) + " views in " + std::to_string(static_cast<int>(ms)) +
            " ms (descriptors in RAM as " + PrecisionName((*memory)->search_options().precision) +
            ", " + std::to_string((*memory)->descriptor_bytes_per_view()) + " bytes per view)");
  if (const HeadStatus head = (*memory)->head().status(); head.ready) {
    log::Info("classifier head loaded: " + std::to_string(head.record->categories.size()) +
              " outputs, trained on " + std::to_string(head.record->views) +
              " views; classifier = " + ClassifierModeName(config.classifier));
  } else if (!head.problem.empty()) {
    log::Warn("classifier head not used: " + head.problem);
  }
  if (search.index == SearchIndex::kClusters) {
    const std::size_t lists = (*memory)->index_lists();
    log::Info(lists > 0 ? "search_index = clusters: " + std::to_string(lists) +
                              " lists, a query scans the " + std::to_string(config.index_probe) +
                              " nearest (approximate)"
                        : "search_index = clusters: the memory holds fewer than " +
                              std::to_string(InstanceMemory::kIndexMinDescriptors) +
                              " descriptors (views x stored frames), every query is compared "
                              "with every view");
  }
  service.SetMemory(memory->get());
  health.Set(true);
  log::Info("serving");
  systemd::NotifyReady("serving " + std::to_string(counts.views) + " views of " +
                       std::to_string(counts.categories) + " categories on " + config.listen);
  const std::optional<std::chrono::microseconds> watchdog = systemd::WatchdogPeriod();
  if (watchdog) log::Info("systemd watchdog every " + std::to_string(watchdog->count()) + " us");
  Housekeeping housekeeping(**memory, std::chrono::milliseconds(config.sync_interval_ms), watchdog,
                            [&health, &service](const std::string& problem) {
                              health.SetStoreReachable(problem.empty());
                              service.SetStoreProblem(problem);
                            });

  // SIGHUP re-reads the tokens file (a bad file keeps the old tokens); SIGTERM and SIGINT stop
  // the server.
  std::thread signals = StartSignalThread(
      [&service, &config] {
        if (config.tokens_file.empty()) {
          log::Info("SIGHUP: nothing to reload (no tokens_file)");
          return;
        }
        StatusOr<AccessControl> a = AccessControl::FromTokensFile(config.tokens_file);
        if (!a.ok()) {
          log::Error("SIGHUP: keeping the old tokens: " + a.status().message());
          return;
        }
        log::Info("SIGHUP: reloaded " + std::to_string(a->tokens()) + " tokens from " +
                  config.tokens_file);
        service.SetAccess(std::move(a).value());
      },
      [&server, &health, &service, &config](int sig) {
        log::Info(std::string("received ") + (sig == SIGTERM ? "SIGTERM" : "SIGINT") +
                  ", shutting down");
        systemd::NotifyStopping();
        StopServing(*server, health, service, std::chrono::milliseconds(config.shutdown_grace_ms));
      });
  server->Wait();
  signals.join();
  log::Info("stopped");
  return 0;
}

// --version: what a bug report needs to say which daemon, descriptor and model answered.
int PrintVersion(const ServerConfig& config) {
  std::cout << "orthonetd " << ORTHONET_VERSION << "\n";
  StatusOr<std::unique_ptr<Encoder>> encoder = MakeEncoder(config.encoder);
  if (!encoder.ok()) {
    std::cerr << "orthonetd: encoder " << config.encoder.kind << ": " << encoder.status().message()
              << "\n";
    return 2;
  }
  std::cout << "encoder " << (*encoder)->fingerprint() << "\n";
  if (const auto* cnn = dynamic_cast<const CnnEncoder*>(&ShapeEncoder(**encoder))) {
    std::cout << "model " << config.encoder.cnn.model_path << " sha256 " << cnn->model_sha256()
              << "\n";
    std::cout << "cnn engine " << DescribeEngine(*cnn) << "\n";
  }
  return 0;
}

}  // namespace
}  // namespace orthonet

int main(int argc, char** argv) {
  // Before any thread starts, so that only the signal thread receives them.
  orthonet::BlockDaemonSignals();

  orthonet::StatusOr<orthonet::CommandLine> cl = orthonet::ParseCommandLine(argc, argv);
  if (!cl.ok()) {
    std::cerr << "orthonetd: " << cl.status().message() << "\n";
    return 2;
  }
  if (cl->help) {
    std::cout << orthonet::HelpText();
    return 0;
  }
  if (cl->help_markdown) {
    std::cout << orthonet::HelpMarkdown();
    return 0;
  }
  // cnn_model unset: the model installed beside the binary (model_locator.h). Before anything is
  // served or opened, so a daemon without its model says so and where it looked.
  if (cl->config.encoder.kind == "cnn") {
    orthonet::StatusOr<std::string> model =
        orthonet::LocateModel(cl->config.encoder.cnn.model_path, orthonet::DefaultModelFolders());
    if (!model.ok()) {
      std::cerr << "orthonetd: " << model.status().message() << "\n";
      return 2;
    }
    cl->config.encoder.cnn.model_path = *model;
  }
  if (cl->version) return orthonet::PrintVersion(cl->config);
  if (!orthonet::log::Setup(cl->config.log_level)) {
    std::cerr << "orthonetd: unknown log level\n";
    return 2;
  }
  orthonet::log::Info("orthonetd " ORTHONET_VERSION " starting with\n" +
                      orthonet::DescribeConfig(cl->config));
  if (cl->copy_memory) {
    return orthonet::CopyMemoryBetween(cl->copy_memory->first, cl->copy_memory->second);
  }
  return cl->reencode ? orthonet::Reencode(cl->config) : orthonet::Run(cl->config);
}
