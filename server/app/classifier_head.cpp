#include "app/classifier_head.h"

#include <algorithm>
#include <ctime>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <type_traits>

#include "orthonet/core/encoders/cnn_encoder.h"
#include "orthonet/core/encoders/colour_cue_encoder.h"
#include "orthonet/core/status_macros.h"

namespace orthonet {

HeadTraining DefaultHeadTraining() {
  // Chosen on a validation split of ModelNet10's train objects (trained_classifier.md): the
  // cheapest of the configurations within one standard error of the best, a linear softmax
  // over each view's own frame, its views max-pooled. (With frame_up, TrainClassifier trains
  // on every stored frame instead: chosen there the same way.)
  HeadTraining t;
  t.network.hidden.clear();
  return t;
}

std::size_t ConcatenatedViewSize(const Encoder& encoder) {
  const auto* cnn = dynamic_cast<const CnnEncoder*>(&ShapeEncoder(encoder));
  return cnn && cnn->options().pooling == Pooling::kConcat ? cnn->options().feature_dim : 0;
}

HeadTraining TrainingFromReport(const std::string& report) {
  HeadTraining t = DefaultHeadTraining();
  const nlohmann::json j = nlohmann::json::parse(report, nullptr, false);
  if (!j.is_object()) return t;
  ClassifierOptions& o = t.network;
  auto take = [&](const char* key, auto& field) {
    if (j.contains(key) && j[key].is_number()) field = j[key].get<std::decay_t<decltype(field)>>();
  };
  if (j.contains("hidden") && j["hidden"].is_array()) {
    o.hidden = j["hidden"].get<std::vector<std::size_t>>();
  }
  take("dropout", o.dropout);
  take("epochs", o.epochs);
  take("learning_rate", o.learning_rate);
  take("decay", o.decay);
  take("momentum", o.momentum);
  take("batch", o.batch_size);
  take("seed", o.seed);
  if (j.contains("frames") && j["frames"].is_string()) t.all_frames = j["frames"] == "all";
  if (j.contains("pool_views") && j["pool_views"].is_boolean()) {
    t.pool_views = j["pool_views"].get<bool>();
  }
  return t;
}

ClassifierHead::ClassifierHead(MemoryStore& db, std::string fingerprint, std::size_t dimension,
                               std::size_t cue_dimension, std::size_t frames_per_view,
                               std::size_t view_size, unsigned threads)
    : db_(db),
      fingerprint_(std::move(fingerprint)),
      dimension_(dimension),
      shape_(dimension - std::min(cue_dimension, dimension)),
      frames_per_view_(frames_per_view),
      view_size_(view_size),
      threads_(threads == 0 ? 1 : threads) {}

ClassifierHead::~ClassifierHead() {
  cancel_ = true;
  if (worker_.joinable()) worker_.join();
}

Status ClassifierHead::Reload() {
  StatusOr<std::optional<ClassifierRecord>> stored = db_.LoadClassifier();
  if (!stored.ok()) return stored.status();
  std::shared_ptr<const Loaded> loaded;
  std::string problem;
  if (stored->has_value()) {
    ClassifierRecord& r = **stored;
    const std::size_t weights_hash = std::hash<std::string>{}(r.weights);
    {
      // The head already loaded (the change log replays this daemon's own saves too): nothing
      // to read again; only its outputs' names may have changed.
      std::lock_guard lock(mu_);
      if (loaded_ && loaded_->weights_hash == weights_hash &&
          loaded_->record.trained_at == r.trained_at && loaded_->record.encoder == r.encoder) {
        if (loaded_->categories != r.categories) {
          auto renamed = std::make_shared<Loaded>(*loaded_);
          renamed->categories = r.categories;
          renamed->record.categories = r.categories;
          loaded_ = std::move(renamed);
        }
        return Status::Ok();
      }
    }
    if (r.encoder != fingerprint_) {
      problem = "the stored head was trained on descriptors of '" + r.encoder +
                "', not this memory's; call TrainClassifier to train a new one";
    } else {
      StatusOr<DescriptorClassifier> c = DescriptorClassifier::Deserialize(r.weights, threads_);
      if (!c.ok()) {
        problem = "the stored head cannot be read (" + c.status().message() +
                  "); call TrainClassifier to train a new one";
      } else if (c->input_size() != shape_ || c->classes() != r.categories.size()) {
        problem = "the stored head does not fit this memory's descriptors; call TrainClassifier";
      } else {
        auto l = std::make_shared<Loaded>();
        l->classifier = std::make_shared<const DescriptorClassifier>(std::move(c).value());
        l->categories = r.categories;
        l->weights_hash = weights_hash;
        r.weights.clear();
        const nlohmann::json report = nlohmann::json::parse(r.report, nullptr, false);
        if (report.is_object() && report.contains("train_seconds")) {
          l->train_seconds = report["train_seconds"].get<double>();
        }
        l->record = std::move(r);
        loaded = std::move(l);
      }
    }
  }
  std::lock_guard lock(mu_);
  loaded_ = std::move(loaded);
  if (!training_) problem_ = problem;
  return Status::Ok();
}

Status ClassifierHead::StartTraining(const HeadTraining& training) {
  if (Status s = training.network.Validate(); !s.ok()) return s;
  ORTHONET_RETURN_IF_ERROR(db_.CheckWritable());
  StatusOr<std::vector<CategoryRecord>> categories = db_.ListCategories();
  if (!categories.ok()) return categories.status();
  if (categories->size() < 2) {
    return FailedPrecondition("a classifier needs at least two categories; the memory has " +
                              std::to_string(categories->size()));
  }
  std::lock_guard lock(mu_);
  if (training_) {
    return FailedPrecondition(
        "a training is already running (epoch " + std::to_string(progress_.epoch) + " of " +
        std::to_string(progress_.epochs) + "); wait for it (GetClassifierInfo) and train again");
  }
  if (worker_.joinable()) worker_.join();  // the last one has finished
  training_ = true;
  cancel_ = false;
  edits_.clear();
  progress_ = TrainingProgress{0, training.network.epochs, 0, 0};
  problem_.clear();
  worker_ = std::thread([this, training] { Train(training); });
  return Status::Ok();
}

bool ClassifierHead::WaitForTraining(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock lock(mu_);
  return done_.wait_until(lock, deadline, [&] { return !training_; });
}

void ClassifierHead::Train(HeadTraining training) {
  const auto t0 = std::chrono::steady_clock::now();
  auto fail = [&](const std::string& why) {
    std::lock_guard lock(mu_);
    problem_ = "training failed: " + why;
    training_ = false;
    done_.notify_all();
  };
  // The stored views of this memory's fingerprint, in id order; outputs in category name order.
  std::vector<float> rows;
  std::vector<std::string> labels_by_name;
  std::uint64_t views = 0, last_id = 0;
  const std::size_t frames = training.all_frames ? frames_per_view_ : 1;
  Status read = db_.ForEachView([&](LoadedView&& v) {
    if (v.encoder != fingerprint_ || v.descriptor.size() != dimension_ * frames_per_view_) return;
    ++views;
    last_id = std::max(last_id, v.id);
    for (std::size_t f = 0; f < frames; ++f) {
      const auto from = v.descriptor.begin() + static_cast<std::ptrdiff_t>(f * dimension_);
      rows.insert(rows.end(), from, from + static_cast<std::ptrdiff_t>(shape_));
    }
    for (std::size_t f = 0; f < frames; ++f) labels_by_name.push_back(v.category);
  });
  if (!read.ok()) return fail(read.message());
  std::set<std::string> names(labels_by_name.begin(), labels_by_name.end());
  std::vector<std::string> categories(names.begin(), names.end());
  std::map<std::string, int> index;
  for (std::size_t i = 0; i < categories.size(); ++i) index[categories[i]] = static_cast<int>(i);
  std::vector<int> labels;
  labels.reserve(labels_by_name.size());
  for (const std::string& c : labels_by_name) labels.push_back(index[c]);
  labels_by_name.clear();

  training.network.threads = threads_;
  training.network.max_pool = training.pool_views ? view_size_ : 0;
  StatusOr<DescriptorClassifier> trained = DescriptorClassifier::Train(
      rows, labels, categories.size(), training.network, [&](const TrainingProgress& p) {
        std::lock_guard lock(mu_);
        progress_ = p;
        return !cancel_.load();
      });
  rows.clear();
  if (!trained.ok()) return fail(trained.status().message());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  ClassifierRecord record;
  record.encoder = fingerprint_;
  record.views = views;
  record.last_view_id = last_id;
  record.weights = trained->Serialize();
  record.trained_at = static_cast<std::int64_t>(std::time(nullptr));
  const ClassifierOptions& o = training.network;
  nlohmann::json report = {{"hidden", o.hidden},
                           {"dropout", o.dropout},
                           {"epochs", o.epochs},
                           {"learning_rate", o.learning_rate},
                           {"decay", o.decay},
                           {"momentum", o.momentum},
                           {"batch", o.batch_size},
                           {"seed", o.seed},
                           {"frames", training.all_frames ? "all" : "own"},
                           {"pool_views", training.network.max_pool != 0},
                           {"training_rows", labels.size()},
                           {"train_seconds", seconds}};
  auto loaded = std::make_shared<Loaded>();
  loaded->classifier = std::make_shared<const DescriptorClassifier>(std::move(trained).value());
  loaded->train_seconds = seconds;

  std::lock_guard lock(mu_);
  report["final_loss"] = progress_.loss;
  report["final_train_accuracy"] = progress_.train_accuracy;
  record.report = report.dump();
  // Edits committed while it trained, then categories gone meanwhile (another process's
  // forget): their outputs are retired before the head is stored.
  for (const Edit& e : edits_) ApplyEdit(categories, e);
  edits_.clear();
  if (StatusOr<std::vector<CategoryRecord>> now = db_.ListCategories(); now.ok()) {
    std::set<std::string> present;
    for (const CategoryRecord& c : *now) present.insert(c.name);
    for (std::string& c : categories) {
      if (!present.count(c)) c.clear();
    }
  }
  record.categories = categories;
  if (Status s = db_.SaveClassifier(record); !s.ok()) {
    problem_ = "training finished but the head could not be stored: " + s.message();
    training_ = false;
    done_.notify_all();
    return;
  }
  loaded->categories = std::move(categories);
  record.weights.clear();
  loaded->record = std::move(record);
  loaded_ = std::move(loaded);
  problem_.clear();
  training_ = false;
  done_.notify_all();
}

std::optional<HeadDecision> ClassifierHead::Decide(std::span<const float> descriptor,
                                                   std::string_view memory_category) const {
  std::shared_ptr<const Loaded> loaded;
  {
    std::lock_guard lock(mu_);
    loaded = loaded_;
  }
  if (!loaded || memory_category.empty() ||
      std::find(loaded->categories.begin(), loaded->categories.end(), memory_category) ==
          loaded->categories.end()) {
    return std::nullopt;
  }
  if (descriptor.size() < shape_) return std::nullopt;
  StatusOr<std::vector<float>> p = loaded->classifier->Predict(descriptor.first(shape_));
  if (!p.ok()) return std::nullopt;
  std::map<std::string, float> by_category;
  for (std::size_t i = 0; i < p->size(); ++i) {
    if (!loaded->categories[i].empty()) by_category[loaded->categories[i]] += (*p)[i];
  }
  if (by_category.empty()) return std::nullopt;
  const auto best =
      std::max_element(by_category.begin(), by_category.end(),
                       [](const auto& a, const auto& b) { return a.second < b.second; });
  return HeadDecision{best->first, best->second};
}

bool ClassifierHead::ready() const {
  std::lock_guard lock(mu_);
  return loaded_ != nullptr;
}

void ClassifierHead::ApplyEdit(std::vector<std::string>& categories, const Edit& edit) {
  for (std::string& c : categories) {
    if (c == edit.from) c = edit.to;
  }
}

void ClassifierHead::OnForgotten(std::string_view category) { OnRenamed(category, ""); }

void ClassifierHead::OnRenamed(std::string_view from, std::string_view to) {
  const Edit edit{std::string(from), std::string(to)};
  std::lock_guard lock(mu_);
  if (training_) edits_.push_back(edit);
  if (!loaded_) return;
  auto edited = std::make_shared<Loaded>(*loaded_);
  ApplyEdit(edited->categories, edit);
  edited->record.categories = edited->categories;
  loaded_ = std::move(edited);
}

HeadStatus ClassifierHead::status() const {
  std::lock_guard lock(mu_);
  HeadStatus s;
  s.ready = loaded_ != nullptr;
  s.training = training_;
  s.progress = progress_;
  s.problem = problem_;
  if (loaded_) {
    s.record = loaded_->record;
    s.train_seconds = loaded_->train_seconds;
  }
  return s;
}

}  // namespace orthonet
