// Operations: what operators ask of the memory beside recognizing and teaching: its categories and
// views as stored, facts about its store, a backup, training the classifier head, and the two
// offline operations of orthonetd (--reencode, --copy-memory). The RPC handlers and main() call
// these; they are the only way either reaches the store, so they are tested in process
// (tests/server/operations_test.cpp).
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "app/classifier_head.h"
#include "app/learned_memory.h"
#include "app/server_config.h"
#include "orthonet/core/encoders/encoder.h"
#include "orthonet/storage/memory_copy.h"
#include "orthonet/storage/memory_store.h"

namespace orthonet {

// What GetMemoryInfo and GetStats say of the store.
struct StoreFacts {
  std::string path;
  std::string backend;  // "sqlite" or "postgresql"
  int schema_version = 0;
  std::uint64_t bytes = 0;
  bool read_only = false;
};

// A stored view drawn as the CNN sees it (GetViewImages).
struct StoredViewImages {
  std::string category;
  std::uint64_t points = 0;       // of the cloud as taught
  std::array<cv::Mat, 3> images;  // indexed by ViewPlane: front, top, right side
};

struct BackupWritten {
  std::string path;
  std::uint64_t bytes = 0;
  double seconds = 0;
};

// TrainClassifier's request on core types: 0, empty or false keep the measured default.
struct ClassifierTrainingRequest {
  bool linear = false;
  std::vector<std::size_t> hidden_layers;
  std::size_t epochs = 0;
  float learning_rate = 0;
  std::uint64_t seed = 0;
  std::string frames;  // "own", "all" or "" (all with frame_up and several stored frames)
  // Wait until the training is done, or until `deadline` / `cancelled()`.
  bool wait = false;
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
  std::function<bool()> cancelled = [] { return false; };
};

class Operations {
 public:
  Operations(const ServerConfig& config, MemoryStore& store);

  // FAILED_PRECONDITION (read-only, say) when the store takes no writes now.
  Status CheckWritable() const { return store_.CheckWritable(); }
  StoreFacts Facts() const;
  std::uint64_t StorageBytes() const { return store_.StorageBytes(); }

  StatusOr<std::vector<CategoryRecord>> ListCategories() const;
  // One category and its stored views; INVALID_ARGUMENT for an empty name, NOT_FOUND if none.
  StatusOr<std::pair<CategoryRecord, std::vector<ViewRecord>>> GetCategory(
      const std::string& name) const;

  // One stored view's three orthographic projections, rendered from its cloud as taught with
  // config's cleanup and frame and the cnn_* image settings (whichever encoder runs): the images
  // the CNN sees. NOT_FOUND if there is no such view.
  StatusOr<StoredViewImages> RenderStoredView(std::uint64_t view_id) const;

  // A consistent copy of the memory in backup_dir() as `file_name` (empty: a dated name): a plain
  // file name of at most kMaxNameLength characters, never overwriting a file.
  StatusOr<BackupWritten> Backup(std::string file_name) const;
  // config backup_dir, else the SQLite file's folder; empty for PostgreSQL without backup_dir.
  const std::string& backup_dir() const { return backup_dir_; }

  // Starts training `memory`'s head as `request` asks (and waits for it when asked); returns
  // how it trains. DEADLINE_EXCEEDED when the wait ended first: the training goes on.
  StatusOr<HeadTraining> TrainClassifier(LearnedMemory& memory,
                                         const ClassifierTrainingRequest& request) const;

  // --reencode: every stored view's descriptor made again from its raw cloud by `encoder` with
  // `config`'s cleanup, frame and stored frames, in one transaction, and a stored classifier head
  // trained again as it was. Returns the views re-encoded.
  static StatusOr<std::uint64_t> Reencode(const ServerConfig& config, const Encoder& encoder,
                                          MemoryStore& store);
  // --copy-memory: the whole memory at `from` into the empty one at `to`, checked by its digest.
  static StatusOr<MemoryDigest> CopyBetween(const std::string& from, const std::string& to);

 private:
  const ServerConfig& config_;
  MemoryStore& store_;
  std::string backup_dir_;
};

// A category name a request names: only emptiness is refused (a label stored by an older build
// stays reachable, so names of existing categories are not validated again).
Status CheckExistingLabel(const std::string& label);

// config stored_frames; "auto" (unset) takes the encoder's.
StoredFrames ResolveStoredFrames(const ServerConfig& config, const Encoder& encoder);

}  // namespace orthonet
