#include "app/operations.h"

#include <algorithm>
#include <ctime>
#include <filesystem>
#include <limits>
#include <optional>

#include "app/log.h"
#include "app/request_limits.h"
#include "app/stored_view_cloud.h"
#include "orthonet/core/encoders/view_renderer.h"
#include "orthonet/core/geometry/stored_frames.h"
#include "orthonet/core/status_macros.h"

namespace orthonet {
namespace {

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string DatedBackupName() {
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &utc);
  return std::string("orthonet-backup-") + stamp + ".db";
}

// Stored views were validated when taught; only what their frame itself needs is required when
// they are prepared again (re-encoding, drawing one).
ValidationLimits StoredViewLimits(ValidationLimits limits) {
  limits.min_points = 3;
  limits.max_points = std::numeric_limits<std::size_t>::max();
  return limits;
}

// A stored head was trained on the old descriptors: it is trained again, as it was, on the new.
Status RetrainHead(const ServerConfig& config, const Encoder& encoder, MemoryStore& store,
                   const std::string& fingerprint, StoredFrames frames) {
  StatusOr<std::optional<ClassifierRecord>> stored = store.LoadClassifier();
  if (!stored.ok())
    return Internal("cannot read the classifier head: " + stored.status().message());
  if (!stored->has_value()) return Status::Ok();
  log::Info("retraining the classifier head on the new descriptors");
  ClassifierHead head(store, fingerprint, encoder.dimension(), encoder.cue_dimension(),
                      FrameCount(frames), ConcatenatedViewSize(encoder), config.classifier_threads);
  if (Status t = head.StartTraining(TrainingFromReport((*stored)->report)); !t.ok()) {
    return Status(t.code(), "the classifier head was not retrained (" + t.message() +
                                "); the memory is re-encoded, call TrainClassifier");
  }
  head.WaitForTraining(std::chrono::steady_clock::time_point::max());
  if (const HeadStatus h = head.status(); !h.problem.empty() || !h.ready) {
    return Internal("the classifier head was not retrained: " + h.problem);
  }
  log::Info("classifier head retrained in " + std::to_string(head.status().train_seconds) + " s");
  return Status::Ok();
}

}  // namespace

Status CheckExistingLabel(const std::string& label) {
  if (label.empty()) return InvalidArgument("category is empty; give the category's name");
  return Status::Ok();
}

StoredFrames ResolveStoredFrames(const ServerConfig& config, const Encoder& encoder) {
  return config.stored_frames.value_or(encoder.default_stored_frames());
}

Operations::Operations(const ServerConfig& config, MemoryStore& store)
    : config_(config),
      store_(store),
      // A PostgreSQL memory has no folder: Backup needs backup_dir then.
      backup_dir_(!config.backup_dir.empty() ? config.backup_dir
                  : IsPostgresLocation(config.database)
                      ? std::string()
                      : std::filesystem::absolute(config.database).parent_path().string()) {}

StoreFacts Operations::Facts() const {
  return {.path = store_.path(),
          .backend = IsPostgresLocation(config_.database) ? "postgresql" : "sqlite",
          .schema_version = store_.schema_version(),
          .bytes = store_.StorageBytes(),
          .read_only = store_.read_only()};
}

StatusOr<std::vector<CategoryRecord>> Operations::ListCategories() const {
  return store_.ListCategories();
}

StatusOr<std::pair<CategoryRecord, std::vector<ViewRecord>>> Operations::GetCategory(
    const std::string& name) const {
  ORTHONET_RETURN_IF_ERROR(CheckExistingLabel(name));
  return store_.GetCategory(name);
}

StatusOr<StoredViewImages> Operations::RenderStoredView(std::uint64_t view_id) const {
  ORTHONET_ASSIGN_OR_RETURN(StoredViewCloud stored, store_.LoadViewCloud(view_id));
  ORTHONET_ASSIGN_OR_RETURN(
      PreparedObject object,
      PrepareObject(CloudOfView(stored.raw.xyz, stored.raw.rgb, stored.raw.frame_id),
                    StoredViewLimits(config_.limits), config_.cleanup, config_.frame));
  return StoredViewImages{.category = std::move(stored.category),
                          .points = stored.raw.xyz.size() / 3,
                          .images = RenderObject(object, config_.encoder.cnn.render)};
}

StatusOr<BackupWritten> Operations::Backup(std::string file_name) const {
  if (file_name.empty()) file_name = DatedBackupName();
  const bool valid = file_name.size() <= kMaxNameLength && file_name[0] != '.' &&
                     file_name.find_first_not_of(
                         "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                         "0123456789._-") == std::string::npos;
  if (!valid) {
    return InvalidArgument("file_name '" + file_name +
                           "' must be a plain file name: letters, digits and ._- only, no "
                           "folders, not starting with '.', at most " +
                           kMaxNameLengthText + " characters");
  }
  if (backup_dir_.empty()) {
    return FailedPrecondition(
        "this memory lives in PostgreSQL, which has no folder to write a backup beside: set "
        "backup_dir in orthonetd's configuration (or use pg_dump on the database)");
  }
  BackupWritten out;
  out.path = (std::filesystem::path(backup_dir_) / file_name).string();
  const auto t0 = std::chrono::steady_clock::now();
  ORTHONET_ASSIGN_OR_RETURN(out.bytes, store_.Backup(out.path));
  out.seconds = SecondsSince(t0);
  return out;
}

StatusOr<HeadTraining> Operations::TrainClassifier(LearnedMemory& memory,
                                                   const ClassifierTrainingRequest& request) const {
  HeadTraining training = DefaultHeadTraining();
  if (request.linear && !request.hidden_layers.empty()) {
    return InvalidArgument(
        "linear and hidden_layers exclude each other: a linear softmax has no hidden layer");
  }
  if (request.linear) training.network.hidden.clear();
  if (!request.hidden_layers.empty()) training.network.hidden = request.hidden_layers;
  if (request.epochs > 0) training.network.epochs = request.epochs;
  if (request.learning_rate != 0) training.network.learning_rate = request.learning_rate;
  if (request.seed != 0) training.network.seed = request.seed;
  if (!request.frames.empty() && request.frames != "own" && request.frames != "all") {
    return InvalidArgument("frames is \"" + request.frames +
                           "\": own (each view's own frame), all (every frame it is stored "
                           "under) or empty (all with frame_up and several stored frames, else "
                           "own)");
  }
  ClassifierHead& head = memory.head();
  // Upright frames' quarter turns are the one axis a frame cannot settle: trained on all of them,
  // the head stops depending on it (chosen on validation, trained_classifier.md).
  training.all_frames = request.frames.empty()
                            ? config_.frame.up.has_value() && head.frames_per_view() > 1
                            : request.frames == "all";
  if (training.all_frames && request.epochs == 0) {
    training.network.epochs =
        std::max<std::size_t>(1, training.network.epochs / head.frames_per_view());
  }
  ORTHONET_RETURN_IF_ERROR(head.StartTraining(training));
  if (request.wait) {
    // Woken every 200 ms to see whether the caller went.
    while (!head.WaitForTraining(std::min(
        request.deadline, std::chrono::steady_clock::now() + std::chrono::milliseconds(200)))) {
      if (request.cancelled() || std::chrono::steady_clock::now() >= request.deadline) {
        return DeadlineExceeded(
            "the training goes on in the background; follow it with GetClassifierInfo");
      }
    }
  }
  return training;
}

StatusOr<std::uint64_t> Operations::Reencode(const ServerConfig& config, const Encoder& encoder,
                                             MemoryStore& store) {
  const StoredFrames frames = ResolveStoredFrames(config, encoder);
  const std::string fingerprint =
      MemoryFingerprint(encoder.fingerprint(), frames, config.cleanup, config.frame);
  log::Info("re-encoding " + RedactedLocation(config.database) + " with " + fingerprint);
  const ValidationLimits relaxed = StoredViewLimits(config.limits);
  const auto t0 = std::chrono::steady_clock::now();
  StatusOr<std::uint64_t> n = store.Reencode(
      fingerprint,
      [&](const RawView& raw) -> StatusOr<std::vector<float>> {
        ORTHONET_ASSIGN_OR_RETURN(PreparedObject object,
                                  PrepareObject(CloudOfView(raw.xyz, raw.rgb, raw.frame_id),
                                                relaxed, config.cleanup, config.frame));
        const PreparedObject* one[] = {&object};
        ORTHONET_ASSIGN_OR_RETURN(std::vector<Descriptor> d, EncodeForMemory(one, frames, encoder));
        return std::move(d.front());
      },
      [](std::uint64_t done, std::uint64_t total) {
        if (done % 500 == 0 || done == total) {
          log::Info("re-encoded " + std::to_string(done) + "/" + std::to_string(total));
        }
      });
  if (!n.ok()) {
    return Status(n.status().code(),
                  "re-encoding failed, the memory is unchanged: " + n.status().message());
  }
  log::Info("re-encoded " + std::to_string(*n) + " views in " + std::to_string(SecondsSince(t0)) +
            " s");
  ORTHONET_RETURN_IF_ERROR(RetrainHead(config, encoder, store, fingerprint, frames));
  return n;
}

StatusOr<MemoryDigest> Operations::CopyBetween(const std::string& from, const std::string& to) {
  const auto t0 = std::chrono::steady_clock::now();
  StoreOptions source_options;
  source_options.read_only = true;
  ORTHONET_ASSIGN_OR_RETURN(std::unique_ptr<MemoryStore> source,
                            OpenMemoryStore(from, source_options));
  ORTHONET_ASSIGN_OR_RETURN(std::unique_ptr<MemoryStore> target, OpenMemoryStore(to));
  ORTHONET_ASSIGN_OR_RETURN(MemoryDigest copied, CopyMemory(*source, *target));
  log::Info("copied " + RedactedLocation(from) + " to " + RedactedLocation(to) + ": " +
            copied.ToString() + " (identical in both) in " + std::to_string(SecondsSince(t0)) +
            " s");
  return copied;
}

}  // namespace orthonet
