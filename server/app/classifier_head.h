// ClassifierHead: the paper's trained classifier (core's DescriptorClassifier) as an optional head
// over the learned memory. TrainClassifier trains it in the background on the stored descriptors
// (one training at a time), then stores it with what it was trained on (MemoryStore's
// ClassifierRecord) and puts it in service. The instance memory stays the memory: the head only
// decides among the categories it was trained on, so a category taught later is still
// recognized by its views. Forgetting a category retires its output, a rename follows it (in
// the store, in the same transaction as the edit, and here); a restart reloads the head. A
// head trained on another encoder's descriptors is never used.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "app/classifier_mode.h"
#include "orthonet/core/classifier/descriptor_classifier.h"
#include "orthonet/core/encoders/encoder.h"
#include "orthonet/core/status.h"
#include "orthonet/storage/memory_store.h"

namespace orthonet {

// How a head is trained: the network, and which stored frames of each view are training rows.
struct HeadTraining {
  ClassifierOptions network;
  // Every stored frame of a view (its four sign choices under stored_frames = all-signs, its
  // quarter turns with frame_up) is a training row; false: only the view's own frame, as a
  // query arrives.
  bool all_frames = false;
  // A descriptor of concatenated views (the CNN's default cnn_pooling) is max-pooled over its
  // views first, as in the paper: a third of the input, as accurate (trained_classifier.md).
  bool pool_views = true;
};
// The measured defaults (docs/results/trained_classifier.md).
HeadTraining DefaultHeadTraining();
// The floats of one view in the encoder's descriptor when it concatenates views (the CNN's
// cnn_pooling = concat), else 0.
std::size_t ConcatenatedViewSize(const Encoder& encoder);
// How a stored head was trained (its ClassifierRecord::report), to train it again the same way
// (--reencode); what the report does not say keeps its default.
HeadTraining TrainingFromReport(const std::string& report);

struct HeadDecision {
  std::string category;
  float probability = 0;  // the softmax's, summed over outputs that name the category
};

struct HeadStatus {
  bool ready = false;  // a head is loaded and decides for its categories
  bool training = false;
  TrainingProgress progress;               // of the running or the last training
  std::optional<ClassifierRecord> record;  // the loaded head (weights left out)
  double train_seconds = 0;                // of the loaded head, as trained
  // Why the last training failed or why the stored head is not used; empty when all is well.
  std::string problem;
};

class ClassifierHead {
 public:
  // `fingerprint`: the memory's (MemoryFingerprint); `frames_per_view`: descriptors per stored
  // view, each `dimension` floats; `view_size`: the floats of one view in a descriptor of
  // concatenated views, 0 for any other descriptor.
  // dimension: values per stored frame; the last cue_dimension of them (the colour cue) are not
  // the head's input (its views pool over the shape part).
  ClassifierHead(MemoryStore& db, std::string fingerprint, std::size_t dimension,
                 std::size_t cue_dimension, std::size_t frames_per_view, std::size_t view_size,
                 unsigned threads);
  ~ClassifierHead();  // cancels a running training and waits for it
  ClassifierHead(const ClassifierHead&) = delete;
  ClassifierHead& operator=(const ClassifierHead&) = delete;

  // (Re)reads the stored head. None stored: no head. One of another fingerprint or unreadable:
  // no head, and status().problem says why (OK is still returned: the memory serves alone).
  Status Reload();

  // Starts training on the stored views. FAILED_PRECONDITION while a training runs or with
  // fewer than two categories; INVALID_ARGUMENT for bad options.
  Status StartTraining(const HeadTraining& training);
  // Waits until no training runs or `deadline` passes; true if none runs.
  bool WaitForTraining(std::chrono::steady_clock::time_point deadline);

  // The head's answer for a query descriptor (its own frame) whose memory answer is
  // `memory_category`; nullopt without a usable head or when the head has no output for that
  // category (taught after the training: the memory's to answer). One snapshot of the head
  // serves both the check and the prediction.
  std::optional<HeadDecision> Decide(std::span<const float> descriptor,
                                     std::string_view memory_category) const;
  bool ready() const;
  // Descriptors per stored view (the frames it is stored under).
  std::size_t frames_per_view() const { return frames_per_view_; }

  // The memory's edits, after they were committed (the store updated its copy in the same
  // transaction): a forgotten category's output is never chosen again, a renamed one answers
  // by its new name. A training that is running applies them to its head before storing it.
  void OnForgotten(std::string_view category);
  void OnRenamed(std::string_view from, std::string_view to);

  HeadStatus status() const;

 private:
  struct Loaded {
    std::shared_ptr<const DescriptorClassifier> classifier;
    std::vector<std::string> categories;  // per output; "" = retired
    ClassifierRecord record;              // weights cleared
    std::size_t weights_hash = 0;         // of the weights it was read from
    double train_seconds = 0;
  };
  struct Edit {
    std::string from, to;  // to == "": forgotten
  };
  void Train(HeadTraining training);
  static void ApplyEdit(std::vector<std::string>& categories, const Edit& edit);

  MemoryStore& db_;
  const std::string fingerprint_;
  // shape_: the head's input, the first shape_ values of each frame's dimension_.
  const std::size_t dimension_, shape_, frames_per_view_, view_size_;
  const unsigned threads_;

  mutable std::mutex mu_;
  std::condition_variable done_;
  std::shared_ptr<const Loaded> loaded_;  // replaced whole (an edit copies the categories)
  bool training_ = false;
  TrainingProgress progress_;
  std::string problem_;
  std::vector<Edit> edits_;  // committed while a training runs
  std::atomic<bool> cancel_{false};
  std::thread worker_;
};

}  // namespace orthonet
