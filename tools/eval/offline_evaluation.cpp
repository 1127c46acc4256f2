#include "offline_evaluation.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <unordered_set>

#include "orthonet/core/encoders/cnn_encoder.h"
#include "orthonet/core/encoders/colour_cue_encoder.h"
#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/geometry/prepared_object.h"
#include "orthonet/core/memory/instance_memory.h"

namespace orthonet {
namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

struct Encoded {
  std::vector<float> features;  // CNN: the 3 view features one after another; else the descriptor
  bool ok = false;
  double load = 0, frame = 0, render = 0, cnn = 0, encode = 0;
};

void EncodeOne(const ManifestEntry& entry, const Encoder& encoder, const CnnEncoder* cnn,
               Encoded& e, int variants, bool swap_axes, const FrameOptions& frame,
               std::size_t points_per_object, const CleanupOptions& cleanup) {
  const auto t0 = Clock::now();
  StatusOr<PointCloud> cloud = LoadPcdFile(entry.path);
  const auto t1 = Clock::now();
  e.load = Ms(t1 - t0);
  if (!cloud.ok()) return;
  StatusOr<PreparedObject> object = PrepareObject(
      ThinCloud(std::move(cloud).value(), points_per_object), ValidationLimits{}, cleanup, frame);
  const auto t2 = Clock::now();
  e.frame = Ms(t2 - t1);
  if (!object.ok()) return;
  if (cnn) {
    std::vector<cv::Mat> images;
    for (int variant = 0; variant < variants; ++variant) {
      // Variants 4-7 are the mirror images, or with swap_axes the frames with X and Y swapped.
      const bool upper = variant & 4;
      // An upright frame's variants 1-3 are its quarter turns about up, as the daemon stores.
      const std::array<cv::Mat, 3> views = cnn->Render(
          variant == 0                      ? *object
          : object->frame.upright && !upper ? WithQuarterTurns(*object, variant)
          : swap_axes && upper ? WithFlippedAxes(WithSwappedAxes(*object), variant & 1, variant & 2)
                               : WithFlippedAxes(*object, variant & 1, variant & 2, upper));
      images.insert(images.end(), views.begin(), views.end());
    }
    const auto t3 = Clock::now();
    e.render = Ms(t3 - t2);
    StatusOr<cv::Mat> f = cnn->Forward(images, cnn->options().feature_output);
    e.cnn = Ms(Clock::now() - t3);
    if (!f.ok()) return;
    const cv::Mat flat = f->reshape(1, 1);
    e.features.assign(flat.ptr<float>(0), flat.ptr<float>(0) + flat.total());
  } else {
    StatusOr<Descriptor> d = encoder.Encode(*object);
    e.encode = Ms(Clock::now() - t2);
    if (!d.ok()) return;
    e.features = std::move(d).value();
  }
  e.ok = true;
}

// Frames and images in parallel; the CNN forward itself is serialised inside the encoder and uses
// OpenCV's own threads.
std::vector<Encoded> EncodeAll(const std::vector<ManifestEntry>& entries, const Encoder& encoder,
                               const OfflineOptions& options, const char* what, int variants) {
  const auto* cnn = dynamic_cast<const CnnEncoder*>(&ShapeEncoder(encoder));
  std::vector<Encoded> out(entries.size());
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex print;
  const auto start = Clock::now();
  auto work = [&] {
    for (std::size_t i; (i = next++) < entries.size();) {
      EncodeOne(entries[i], encoder, cnn, out[i], variants, options.augment_swaps,
                FrameOptions{options.sign_rule, options.up}, options.points_per_object,
                options.cleanup);
      const std::size_t n = ++done;
      if (options.progress && (n % 100 == 0 || n == entries.size())) {
        std::lock_guard lock(print);
        const double s = Ms(Clock::now() - start) / 1000;
        std::cerr << "\r" << what << ": " << n << "/" << entries.size() << " objects, "
                  << static_cast<int>(s) << " s, eta "
                  << static_cast<int>(s / n * (entries.size() - n)) << " s   " << std::flush;
        if (n == entries.size()) std::cerr << "\n";
      }
    }
  };
  std::vector<std::thread> pool;
  const unsigned threads = cnn ? 1 : std::max(1u, options.threads);
  for (unsigned t = 0; t < threads; ++t) pool.emplace_back(work);
  for (auto& t : pool) t.join();
  return out;
}

std::vector<float> Normalize(std::vector<float> v, Normalization n) {
  double s = 0;
  switch (n) {
    case Normalization::kNone:
      return v;
    case Normalization::kL1:
      for (float x : v) s += std::abs(x);
      break;
    case Normalization::kL2:
      for (float x : v) s += static_cast<double>(x) * x;
      s = std::sqrt(s);
      break;
    case Normalization::kSqrt:
      for (float& x : v) x = std::sqrt(std::max(0.0f, x));
      return v;
  }
  if (s > 0) {
    for (float& x : v) x = static_cast<float>(x / s);
  }
  return v;
}

// Memory rows of train object i have ids kRowsPerObject * i + 1 + frame (up to eight frames).
constexpr std::size_t kRowsPerObject = 8;

// One query's train objects, nearest first: (distance of the object's nearest frame, category
// index). Only the max_k nearest of each category are kept: all that any vote up to max_k reads.
struct RankedObjects {
  std::vector<std::pair<float, std::uint32_t>> objects;
};

// Ranks the train objects for every non-empty query, in parallel (the memory is only read). With
// leave_one_out, query i is train object i and never sees itself. With `took`, the daemon's
// search (Classify, nearest view) is timed per query.
std::vector<RankedObjects> RankAll(const InstanceMemory& memory,
                                   const std::vector<std::vector<float>>& queries,
                                   bool leave_one_out, std::size_t max_k, unsigned threads,
                                   std::vector<double>* took,
                                   const std::vector<std::string>& categories) {
  std::unordered_map<std::string, std::uint32_t> category_index;
  for (std::uint32_t c = 0; c < categories.size(); ++c) category_index[categories[c]] = c;
  std::vector<RankedObjects> out(queries.size());
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t i; (i = next++) < queries.size();) {
      if (queries[i].empty()) continue;
      if (took) {
        const auto t0 = Clock::now();
        (void)memory.Classify(queries[i], 1, 0);
        (*took)[i] = Ms(Clock::now() - t0);
      }
      std::unordered_set<std::uint64_t> seen;
      std::vector<std::size_t> per_category(categories.size(), 0);
      for (const Neighbour& n : memory.Nearest(queries[i], memory.num_views())) {
        const std::uint64_t object = (n.view_id - 1) / kRowsPerObject;
        if (leave_one_out && object == i) continue;
        if (!seen.insert(object).second) continue;  // a farther frame of an object already ranked
        const std::uint32_t c = category_index.at(n.category);
        if (per_category[c]++ < max_k) out[i].objects.emplace_back(n.distance, c);
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < std::max(1u, threads); ++t) pool.emplace_back(work);
  for (auto& t : pool) t.join();
  return out;
}

// The category a query's ranked objects vote for; -1 for an empty memory. Ties: majority -> the
// smaller summed distance, then the first name; local mean -> the first name.
int Predict(const RankedObjects& ranked, VoteRule vote, std::size_t k, std::size_t categories) {
  const auto& objects = ranked.objects;
  if (objects.empty()) return -1;
  int best = -1;
  if (vote == VoteRule::kLocalMean) {
    LocalMeanScores scores(categories, k);
    for (const auto& [d, c] : objects) scores.Add(d, c);
    float best_score = std::numeric_limits<float>::infinity();
    for (std::uint32_t c = 0; c < categories; ++c) {
      if (scores.Score(c) < best_score) {
        best_score = scores.Score(c);
        best = static_cast<int>(c);
      }
    }
    return best;
  }
  std::vector<std::pair<int, double>> votes(categories, {0, 0.0});
  for (std::size_t i = 0; i < std::min(k, objects.size()); ++i) {
    votes[objects[i].second].first += 1;
    votes[objects[i].second].second += objects[i].first;
  }
  for (std::size_t c = 0; c < categories; ++c) {
    if (votes[c].first == 0) continue;
    if (best < 0 || votes[c].first > votes[best].first ||
        (votes[c].first == votes[best].first && votes[c].second < votes[best].second)) {
      best = static_cast<int>(c);
    }
  }
  return best;
}

// Accuracy of one vote rule and k over ranked queries whose true category index is truth[i]
// (-1: the query could not be encoded and is not counted).
void Score(const std::vector<RankedObjects>& ranked, const std::vector<int>& truth, VoteRule vote,
           std::size_t k, std::size_t nc, const std::vector<std::string>& categories, double& aia,
           double& aca, std::size_t& correct, std::size_t& tested,
           std::map<std::string, double>* per_class, std::vector<std::vector<int>>* confusion) {
  std::vector<int> total(nc, 0), right(nc, 0);
  if (confusion) confusion->assign(nc, std::vector<int>(nc, 0));
  correct = tested = 0;
  for (std::size_t i = 0; i < ranked.size(); ++i) {
    if (truth[i] < 0) continue;
    const int t = truth[i], p = Predict(ranked[i], vote, k, nc);
    ++tested;
    ++total[t];
    if (confusion && p >= 0) ++(*confusion)[t][p];
    if (t == p) {
      ++correct;
      ++right[t];
    }
  }
  aia = tested ? static_cast<double>(correct) / static_cast<double>(tested) : 0;
  double sum = 0;
  int classes = 0;
  for (std::size_t t = 0; t < nc; ++t) {
    if (total[t] == 0) continue;
    const double a = static_cast<double>(right[t]) / total[t];
    if (per_class) (*per_class)[categories[t]] = a;
    sum += a;
    ++classes;
  }
  aca = classes ? sum / classes : 0;
}

// Feature cache: fingerprint, then per object: path, ok, feature count, features, stage times.
void WriteCache(const std::string& path, const std::string& fingerprint,
                const std::vector<ManifestEntry>& entries, const std::vector<Encoded>& enc) {
  std::ofstream out(path, std::ios::binary);
  auto str = [&](const std::string& s) {
    const std::uint64_t n = s.size();
    out.write(reinterpret_cast<const char*>(&n), 8);
    out.write(s.data(), static_cast<std::streamsize>(n));
  };
  str(fingerprint);
  const std::uint64_t count = entries.size();
  out.write(reinterpret_cast<const char*>(&count), 8);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    str(entries[i].path);
    const std::uint64_t n = enc[i].ok ? enc[i].features.size() : 0;
    out.write(reinterpret_cast<const char*>(&n), 8);
    out.write(reinterpret_cast<const char*>(enc[i].features.data()),
              static_cast<std::streamsize>(n * 4));
    const double t[5] = {enc[i].load, enc[i].frame, enc[i].render, enc[i].cnn, enc[i].encode};
    out.write(reinterpret_cast<const char*>(t), sizeof t);
  }
}

bool ReadCache(const std::string& path, const std::string& fingerprint,
               const std::vector<ManifestEntry>& entries, std::vector<Encoded>& enc) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  auto str = [&](std::string& s) {
    std::uint64_t n = 0;
    in.read(reinterpret_cast<char*>(&n), 8);
    if (!in || n > (1u << 20)) return false;
    s.resize(n);
    in.read(s.data(), static_cast<std::streamsize>(n));
    return static_cast<bool>(in);
  };
  std::string fp;
  std::uint64_t count = 0;
  if (!str(fp) || fp != fingerprint) return false;
  in.read(reinterpret_cast<char*>(&count), 8);
  if (count != entries.size()) return false;
  enc.assign(entries.size(), {});
  for (std::size_t i = 0; i < entries.size(); ++i) {
    std::string p;
    std::uint64_t n = 0;
    if (!str(p) || p != entries[i].path) return false;
    in.read(reinterpret_cast<char*>(&n), 8);
    if (!in || n > (1u << 24)) return false;
    enc[i].features.resize(n);
    in.read(reinterpret_cast<char*>(enc[i].features.data()), static_cast<std::streamsize>(n * 4));
    double t[5];
    in.read(reinterpret_cast<char*>(t), sizeof t);
    enc[i] = {std::move(enc[i].features), n > 0, t[0], t[1], t[2], t[3], t[4]};
  }
  return static_cast<bool>(in);
}

// Export: "orthonet-descriptors 1\n", then u64 count; per row: u8 split (0 train, 1 test),
// u64 category length, category, u64 dimension, float32 values. Objects that failed are left out.
Status ExportDescriptors(const std::string& path, const std::vector<ManifestEntry>& train,
                         const std::vector<std::vector<float>>& train_d,
                         const std::vector<ManifestEntry>& test,
                         const std::vector<std::vector<float>>& test_d) {
  std::ofstream out(path, std::ios::binary);
  out << "orthonet-descriptors 1\n";
  std::uint64_t count = 0;
  for (const auto* set : {&train_d, &test_d}) {
    for (const auto& d : *set) count += d.empty() ? 0 : 1;
  }
  out.write(reinterpret_cast<const char*>(&count), 8);
  auto row = [&](std::uint8_t split, const std::string& category, const std::vector<float>& d) {
    if (d.empty()) return;
    const std::uint64_t n = category.size(), dim = d.size();
    out.write(reinterpret_cast<const char*>(&split), 1);
    out.write(reinterpret_cast<const char*>(&n), 8);
    out.write(category.data(), static_cast<std::streamsize>(n));
    out.write(reinterpret_cast<const char*>(&dim), 8);
    out.write(reinterpret_cast<const char*>(d.data()), static_cast<std::streamsize>(dim * 4));
  };
  for (std::size_t i = 0; i < train.size(); ++i) row(0, train[i].category, train_d[i]);
  for (std::size_t i = 0; i < test.size(); ++i) row(1, test[i].category, test_d[i]);
  out.close();
  if (!out) return Internal("cannot write " + path);
  return Status::Ok();
}

}  // namespace

PointCloud ThinCloud(PointCloud cloud, std::size_t count) {
  const std::size_t size = cloud.size();
  // A cloud whose colours do not match its points is left for validation to refuse, not hidden.
  if (size <= count || count == 0 || (!cloud.rgb.empty() && cloud.rgb.size() != size)) return cloud;
  PointCloud out;
  out.frame_id = cloud.frame_id;
  out.points.reserve(count);
  if (!cloud.rgb.empty()) out.rgb.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t from = i * size / count;  // strictly increasing, < size
    out.points.push_back(cloud.points[from]);
    if (!cloud.rgb.empty()) out.rgb.push_back(cloud.rgb[from]);
  }
  return out;
}

const char* NormalizationName(Normalization n) {
  switch (n) {
    case Normalization::kNone:
      return "none";
    case Normalization::kL1:
      return "l1";
    case Normalization::kL2:
      return "l2";
    case Normalization::kSqrt:
      return "sqrt";
  }
  return "?";
}

StatusOr<Normalization> ParseNormalization(const std::string& name) {
  for (Normalization n :
       {Normalization::kNone, Normalization::kL1, Normalization::kL2, Normalization::kSqrt}) {
    if (name == NormalizationName(n)) return n;
  }
  return InvalidArgument("unknown normalisation '" + name + "' (none, l1, l2, sqrt)");
}

StatusOr<OfflineResult> RunOffline(const std::vector<ManifestEntry>& manifest,
                                   const Encoder& encoder, const OfflineOptions& options) {
  const std::vector<ManifestEntry> train =
      SelectEntries(manifest, "train", options.limit_per_class);
  const std::vector<ManifestEntry> test = SelectEntries(manifest, "test", options.limit_per_class);
  if (train.empty() || test.empty())
    return InvalidArgument("manifest has no train or no test rows");
  const auto* cnn = dynamic_cast<const CnnEncoder*>(&ShapeEncoder(encoder));

  OfflineResult r;
  r.encoder = encoder.fingerprint();
  for (const auto& e : manifest) {
    if (std::find(r.categories.begin(), r.categories.end(), e.category) == r.categories.end()) {
      r.categories.push_back(e.category);
    }
  }
  std::sort(r.categories.begin(), r.categories.end());
  auto index_of = [&](const std::string& c) {
    return static_cast<std::size_t>(std::find(r.categories.begin(), r.categories.end(), c) -
                                    r.categories.begin());
  };

  std::vector<Encoded> train_enc, test_enc;
  const std::string key =
      encoder.fingerprint() + (cnn ? "/views" : "") + (options.augment_signs ? "/augmented" : "") +
      (options.augment_mirror ? "/mirrored" : "") + (options.augment_swaps ? "/swapped" : "") +
      "/frame=" + AxisSignRuleName(options.sign_rule) +
      (options.up ? "/up=" + UpDirectionText(options.up) : "") +
      (options.points_per_object ? "/points=" + std::to_string(options.points_per_object) : "") +
      (options.cleanup.enabled() ? "/cleanup" : "") +
      (options.cleanup.smoothing_radius > 0
           ? "/smooth=" + std::to_string(options.cleanup.smoothing_radius)
           : "");
  const int variants =
      options.augment_signs ? (options.augment_mirror || options.augment_swaps ? 8 : 4) : 1;
  // A classifier that averages over a query's frames needs the test objects' variants too (not
  // when it scores held-out train objects, which have theirs); the memory's search still reads
  // only their own frame (the first).
  const bool query_frames = cnn && options.classifier && options.classifier->query_frames &&
                            options.classifier->validation == 0;
  const int test_variants = query_frames ? variants : 1;
  const std::string test_key = key + (test_variants > 1 ? "/query-frames" : "");
  // Each split is read from the cache where its key matches and encoded (and written) otherwise.
  auto load = [&](const std::vector<ManifestEntry>& entries, const char* split,
                  const std::string& split_key, int split_variants) {
    std::vector<Encoded> enc;
    const std::string path = options.cache_path + "." + split;
    if (!options.cache_path.empty() && ReadCache(path, split_key, entries, enc)) {
      if (options.progress) std::cerr << split << " features read from " << path << "\n";
      return enc;
    }
    enc = EncodeAll(entries, encoder, options, split, split_variants);
    if (!options.cache_path.empty()) WriteCache(path, split_key, entries, enc);
    return enc;
  };
  train_enc = load(train, "train", key, variants);
  test_enc = load(test, "test", test_key, test_variants);
  for (const auto* set : {&train_enc, &test_enc}) {
    for (const Encoded& e : *set) r.skipped += e.ok ? 0 : 1;
  }

  std::vector<Pooling> poolings = options.poolings;
  if (!cnn) poolings = {Pooling::kConcat};  // a plain descriptor is used as it is
  const std::size_t view_dim = cnn ? cnn->options().feature_dim : 0;
  const std::size_t max_k = *std::max_element(options.ks.begin(), options.ks.end());
  // True category index of each object; -1 where it could not be encoded (not scored).
  const std::size_t nc = r.categories.size();
  auto truth_of = [&](const std::vector<ManifestEntry>& entries, const std::vector<Encoded>& enc) {
    std::vector<int> truth(entries.size(), -1);
    for (std::size_t i = 0; i < entries.size(); ++i) {
      if (enc[i].ok) truth[i] = static_cast<int>(index_of(entries[i].category));
    }
    return truth;
  };
  const std::vector<int> test_truth = truth_of(test, test_enc),
                         train_truth = truth_of(train, train_enc);
  double pool_ms = 0;
  std::size_t pooled = 0;
  for (Pooling pooling : poolings) {
    // An object's descriptor in its own frame: the first three views of its features.
    auto descriptor = [&](const Encoded& e) {
      if (!cnn) return e.features;
      const auto t0 = Clock::now();
      std::vector<float> d =
          Pool(pooling, std::span<const float>(e.features).first(3 * view_dim), view_dim);
      pool_ms += Ms(Clock::now() - t0);
      ++pooled;
      return d;
    };
    std::vector<std::vector<float>> train_d, test_d;
    // Augmented train rows hold several frames' views: each frame is pooled on its own, once per
    // pooling, into train_frames[object] (train_d stays empty).
    const bool per_frame = options.augment_signs && cnn;
    auto pooled_frames = [&](const Encoded& e) {
      std::vector<std::vector<float>> frames;
      const std::size_t per = 3 * view_dim;
      for (std::size_t v = 0; v * per < e.features.size(); ++v) {
        frames.push_back(
            Pool(pooling, std::span<const float>(e.features).subspan(v * per, per), view_dim));
      }
      return frames;
    };
    std::vector<std::vector<std::vector<float>>> train_frames(per_frame ? train.size() : 0);
    for (std::size_t i = 0; i < train_enc.size(); ++i) {
      const Encoded& e = train_enc[i];
      train_d.push_back(e.ok && !per_frame ? descriptor(e) : std::vector<float>{});
      if (e.ok && per_frame) train_frames[i] = pooled_frames(e);
    }
    for (const Encoded& e : test_enc) test_d.push_back(e.ok ? descriptor(e) : std::vector<float>{});
    if (!options.export_path.empty() && pooling == poolings.front()) {
      // An augmented memory is exported as it is searched: one train row per stored frame.
      std::vector<ManifestEntry> rows;
      std::vector<std::vector<float>> rows_d;
      for (std::size_t i = 0; i < train_frames.size(); ++i) {
        for (const std::vector<float>& frame : train_frames[i]) {
          rows.push_back(train[i]);
          rows_d.push_back(frame);
        }
      }
      if (Status s = ExportDescriptors(options.export_path, per_frame ? rows : train,
                                       per_frame ? rows_d : train_d, test, test_d);
          !s.ok()) {
        return s;
      }
    }
    if (options.classifier) {
      // The classifier sees what the memory holds: every frame of an augmented object.
      std::vector<std::vector<std::vector<float>>> frames = train_frames;
      if (!per_frame) {
        frames.resize(train.size());
        for (std::size_t i = 0; i < train.size(); ++i) {
          if (!train_d[i].empty()) frames[i] = {train_d[i]};
        }
      }
      std::vector<std::vector<std::vector<float>>> test_frames(test.size());
      for (std::size_t i = 0; i < test.size(); ++i) {
        if (!test_enc[i].ok) continue;
        test_frames[i] =
            query_frames ? pooled_frames(test_enc[i]) : std::vector<std::vector<float>>{test_d[i]};
      }
      StatusOr<ClassifierScore> score =
          EvaluateClassifier(frames, train_truth, test_frames, test_truth, r.categories,
                             *options.classifier, options.progress);
      if (!score.ok()) return score.status();
      r.classifier_scores.emplace_back(cnn ? PoolingName(pooling) : "-", std::move(score).value());
    }
    for (Normalization norm : options.normalizations) {
      for (DistanceKind distance : options.distances) {
        // Query descriptors define the size (augmented train rows hold four frames' views).
        std::size_t dim = 0;
        for (std::size_t i = 0; i < test.size() && dim == 0; ++i) dim = test_d[i].size();
        SearchOptions search;
        search.precision = options.precision;
        InstanceMemory memory(dim ? dim : encoder.dimension(), distance, search);
        std::size_t stored = 0;
        for (std::size_t i = 0; i < train.size(); ++i) {
          if (!train_enc[i].ok) continue;
          if (per_frame) {
            for (std::size_t v = 0; v < train_frames[i].size(); ++v) {
              memory.Add(kRowsPerObject * i + v + 1, train[i].category,
                         Normalize(train_frames[i][v], norm));
            }
          } else {
            memory.Add(kRowsPerObject * i + 1, train[i].category, Normalize(train_d[i], norm));
          }
          ++stored;
        }
        r.train = stored;
        // The query descriptors: the test objects, and with leave-one-out the train objects in
        // their own (first) frame.
        std::vector<std::vector<float>> queries(test.size());
        for (std::size_t i = 0; i < test.size(); ++i) {
          if (test_enc[i].ok) queries[i] = Normalize(test_d[i], norm);
        }
        std::vector<std::vector<float>> loo_queries;
        if (options.leave_one_out) {
          loo_queries.resize(train.size());
          for (std::size_t i = 0; i < train.size(); ++i) {
            if (!train_enc[i].ok) continue;
            std::span<const float> views(train_enc[i].features);
            if (per_frame) views = views.first(3 * view_dim);
            loo_queries[i] = Normalize(cnn ? Pool(pooling, views, view_dim) : train_d[i], norm);
          }
        }
        // Every query's ranked objects, computed once for all k and vote rules. The daemon's own
        // search (Classify) is timed on the test queries.
        std::vector<double> took(test.size(), 0);
        const std::vector<RankedObjects> ranked_test =
            RankAll(memory, queries, false, max_k, options.threads, &took, r.categories);
        std::vector<RankedObjects> ranked_loo;
        if (options.leave_one_out) {
          ranked_loo =
              RankAll(memory, loo_queries, true, max_k, options.threads, nullptr, r.categories);
        }
        double search_sum = 0;
        std::size_t searched = 0;
        for (std::size_t i = 0; i < test.size(); ++i) {
          if (!test_enc[i].ok) continue;
          search_sum += took[i];
          ++searched;
        }
        // The nearest-object distances do not depend on the vote or k.
        std::vector<float> nn_d;
        for (const RankedObjects& ro : ranked_test) {
          if (!ro.objects.empty()) nn_d.push_back(ro.objects.front().first);
        }
        std::sort(nn_d.begin(), nn_d.end());
        auto pct = [&](double q) {
          return nn_d.empty()
                     ? 0.0
                     : nn_d[std::min(nn_d.size() - 1, static_cast<std::size_t>(q * nn_d.size()))];
        };
        for (VoteRule vote : options.votes) {
          for (std::size_t k : options.ks) {
            ConfigResult c;
            c.pooling = cnn ? PoolingName(pooling) : "-";
            c.normalization = NormalizationName(norm);
            c.distance = DistanceName(distance);
            c.vote = VoteRuleName(vote);
            c.k = k;
            Score(ranked_test, test_truth, vote, k, nc, r.categories, c.aia, c.aca, c.correct,
                  c.test, &c.per_class, &c.confusion);
            if (options.leave_one_out) {
              std::size_t correct = 0, n = 0;
              Score(ranked_loo, train_truth, vote, k, nc, r.categories, c.loo_aia, c.loo_aca,
                    correct, n, nullptr, nullptr);
            }
            c.nn_p50 = pct(0.5);
            c.nn_p95 = pct(0.95);
            c.nn_p99 = pct(0.99);
            c.nn_max = nn_d.empty() ? 0 : nn_d.back();
            c.search_ms = searched ? search_sum / static_cast<double>(searched) : 0;
            r.test = c.test;
            r.configs.push_back(std::move(c));
          }
        }
      }
    }
  }

  StageTimes& t = r.times;
  std::size_t n = 0;
  for (const auto* set : {&train_enc, &test_enc}) {
    for (const Encoded& e : *set) {
      t.load += e.load;
      t.frame += e.frame;
      t.render += e.render;
      t.cnn += e.cnn;
      t.encode += e.encode;
      ++n;
    }
  }
  if (n) {
    t.load /= n;
    t.frame /= n;
    t.render /= n;
    t.cnn /= n;
    t.encode /= n;
  }
  t.pool = pooled ? pool_ms / pooled : 0;
  t.search = r.configs.empty() ? 0 : r.configs[0].search_ms;
  return r;
}

}  // namespace orthonet
