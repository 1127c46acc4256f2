// orthonet-eval scenes: the scene path (RecognizeScene's segmentation and recognition) on mOSD's
// labelled Kinect tabletop frames. Segmentation: object-level precision and recall at IoU >= 0.5
// against the merged labels, with over- and under-segmentation, per scene type. Recognition: the
// objects found in box and cylinder scenes, taught from the scenes of one half and recognized in
// the other (and the other way round), the scene type as category, through the daemon's pipeline
// (cleanup, stored frames, float16 memory, vote rule, calibrated unknown). Time per stage.
#include <algorithm>
#include <array>
#include <chrono>
#include <functional>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>
#include <sstream>
#include <string>

#include "eval_commands.h"
#include "eval_flags.h"
#include "labelled_scene.h"
#include "orthonet/core/encoders/encoder_factory.h"
#include "orthonet/core/geometry/object_cleanup.h"
#include "orthonet/core/geometry/prepared_object.h"
#include "orthonet/core/geometry/stored_frames.h"
#include "orthonet/core/memory/instance_memory.h"
#include "orthonet/core/memory/open_set.h"
#include "orthonet/core/scenes/scene_keys.h"
#include "orthonet/core/scenes/scene_segmentation.h"

namespace orthonet {
namespace {

constexpr const char* kScenesUsageHead = R"(usage: orthonet-eval scenes [options]

Segmentation and recognition of whole tabletop frames (mOSD: 45 labelled Kinect scenes).

options:
  --dataset DIR            folder of learnN.pcd files (default ../shared/datasets/mosd/learn)
  --scenes SET             all (default), even, odd (a validation half for choosing settings) or
                           a list of numbers
  --encoder NAME           cnn (default, the daemon's), good or vfh
  --no-recognition         segmentation and timing only (no encoder)
  --scene-KEY VALUE        segmentation settings other than the daemon's defaults: each of its
                           scene_* keys, listed below (older names still accepted:
                           --plane-voxel, --min-height, --no-split-stacked, ...)
  --unorganized            cluster as if the frames were unorganized (Euclidean clusters of
                           points, not connected pixels)
  --verbose                per scene, each segment's overlap with the labels
  --iou X                  IoU a segment needs to match a true object (default 0.5)
  --json                   print the result as JSON
  --teach-per-category N   recognition: teach N drawn found objects per category per fold
                           (default 0: all of the fold's)
  --draws D                with --teach-per-category: draws per fold (default 1)
  --size-weight W          recognition: append the objects' metric extents (largest first)
                           times W to every descriptor frame (a measurement of size as a cue;
                           not an orthonetd setting; default 0: none)
)";

// The older names of scene keys, still accepted (the commands in docs/results use them).
constexpr FlagAlias kOldSceneFlags[] = {
    {"--plane-voxel", "scene_plane_voxel"},
    {"--plane-distance", "scene_plane_distance"},
    {"--min-height", "scene_min_height"},
    {"--max-height", "scene_max_height"},
    {"--cluster-tolerance", "scene_cluster_tolerance"},
    {"--min-object-points", "scene_min_object_points"},
    {"--no-split-stacked", "scene_split_stacked", "false"},
    {"--merge-occluded", "scene_merge_occluded"},
    {"--min-object-size", "scene_min_object_size"},
};

// `d` (frames blocks of one descriptor each) with the object's extents in its own frame, largest
// first, times `weight` after each block; `d` itself when the weight is 0.
Descriptor WithSize(const Descriptor& d, std::size_t frames, const PreparedObject& object,
                    float weight) {
  if (!(weight > 0)) return d;
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (const Eigen::Vector3f& p : object.local) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  std::array<float, 3> extent = {hi.x() - lo.x(), hi.y() - lo.y(), hi.z() - lo.z()};
  std::sort(extent.begin(), extent.end(), std::greater<>());
  const std::size_t dim = d.size() / frames;
  Descriptor out;
  out.reserve(d.size() + 3 * frames);
  for (std::size_t f = 0; f < frames; ++f) {
    out.insert(out.end(), d.begin() + static_cast<std::ptrdiff_t>(f * dim),
               d.begin() + static_cast<std::ptrdiff_t>((f + 1) * dim));
    for (float e : extent) out.push_back(weight * e);
  }
  return out;
}

int ScenesUsage(const std::string& e) {
  return UsageError("scenes", e, kScenesUsageHead + EncoderFlagsUsage());
}

struct ScenesOptions {
  std::string dataset = "../shared/datasets/mosd/learn";
  std::vector<int> scenes;
  bool recognition = true, json = false, unorganized = false, verbose = false;
  double iou = 0.5;
  // Few-shot: per fold, teach this many of each category's found objects (drawn), 0 = all.
  std::size_t teach_per_category = 0, draws = 1;
  // Size as a cue (issue 42, item 4; measured, not in the daemon): each descriptor frame gains
  // the object's three extents in metres, largest first, times this weight (chi-squared: shape +
  // weight x relative size difference). 0: none.
  float size_weight = 0;
  SceneOptions scene;
  EncoderSettings encoder = [] {
    EncoderSettings e = DefaultToolEncoderSettings();
    e.kind = "cnn";  // the daemon's default
    return e;
  }();
};

struct Stats {
  std::vector<double> v;
  double mean() const {
    return v.empty() ? 0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  }
  double quantile(double q) const {
    if (v.empty()) return 0;
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    return s[std::min(s.size() - 1, static_cast<std::size_t>(q * static_cast<double>(s.size())))];
  }
};

struct Found {  // one matched object of a box or cylinder scene, ready to teach or ask
  int scene;
  std::string category;
  PreparedObject object;
};

double Ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int ScenesCommand(int argc, char** argv) {
  ScenesOptions o;
  std::string scenes = "all";
  try {
    const std::optional<int> done = ParseFlags(
        argc, argv,
        [&](const std::string& a, const auto& value) -> std::optional<int> {
          if (a == "--dataset") {
            o.dataset = value();
          } else if (a == "--scenes") {
            scenes = value();
          } else if (a == "--verbose") {
            o.verbose = true;
          } else if (a == "--unorganized") {
            o.unorganized = true;
          } else if (a == "--encoder") {
            o.encoder.kind = value();
          } else if (a == "--no-recognition") {
            o.recognition = false;
          } else if (ParseKeyFlag(SceneKeys(), kOldSceneFlags, a, value, o.scene)) {
          } else if (a == "--iou") {
            o.iou = FlagNumber<double>(a, value());
          } else if (a == "--json") {
            o.json = true;
          } else if (a == "--teach-per-category") {
            if (Status s = settings::ParseNumber(a, value(), o.teach_per_category); !s.ok()) {
              return ScenesUsage(s.message());
            }
          } else if (a == "--size-weight") {
            o.size_weight = FlagNumber<float>(a, value());
          } else if (a == "--draws") {
            if (Status s = settings::ParseNumber(a, value(), o.draws); !s.ok() || o.draws == 0) {
              return ScenesUsage("--draws needs a number >= 1");
            }
          } else if (a == "--help" || a == "-h") {
            std::cout << kScenesUsageHead << " The segmentation (orthonetd's scene_* keys):\n"
                      << KeyFlagsUsage(SceneKeys(), SceneOptions{}) << EncoderFlagsUsage();
            return 0;
          } else if (!ParseEncoderFlag(a, value, o.encoder)) {
            return ScenesUsage("unknown option '" + a + "'");
          }
          return std::nullopt;
        },
        ScenesUsage);
    if (done) return *done;
    for (int n = 0; n < 45; ++n) {
      if (scenes == "all" || (scenes == "even" && n % 2 == 0) || (scenes == "odd" && n % 2 == 1)) {
        o.scenes.push_back(n);
      }
    }
    if (scenes != "all" && scenes != "even" && scenes != "odd") {
      for (const std::string& s : SplitList(scenes))
        o.scenes.push_back(FlagNumber<int>("--scenes", s));
    }
  } catch (const std::exception& e) {
    return ScenesUsage(e.what());
  }
  if (Status s = o.scene.Validate(); !s.ok()) return ScenesUsage(s.message());

  std::unique_ptr<Encoder> encoder;
  if (o.recognition) {
    StatusOr<std::unique_ptr<Encoder>> e = MakeEncoder(o.encoder);
    if (!e.ok()) return ScenesUsage(e.status().message());
    encoder = std::move(e).value();
  }
  // As RecognizeScene cleans its objects: downsampled, not clustered again.
  const CleanupOptions cleanup = SceneObjectCleanup(SensorCleanupDefaults());

  std::map<std::string, SegmentationScore> by_type;
  SegmentationScore total;
  Stats filter, plane, above, cluster, segment, prepare, encode, points;
  std::vector<Found> found;
  std::size_t failed = 0;
  for (int n : o.scenes) {
    const std::string path = o.dataset + "/learn" + std::to_string(n) + ".pcd";
    StatusOr<LabelledScene> scene = LoadMosdScene(path, n);
    if (!scene.ok()) {
      std::cerr << "orthonet-eval scenes: " << scene.status().message() << "\n";
      return 1;
    }
    if (o.unorganized) scene->cloud.width = scene->cloud.height = 0;
    StatusOr<SceneSegmentation> s = SegmentScene(scene->cloud, o.scene);
    const auto truth = GroundTruthObjects(*scene);
    std::vector<std::vector<std::uint32_t>> segments;
    if (s.ok()) {
      for (const SceneObject& obj : s->objects) segments.push_back(obj.indices);
      filter.v.push_back(s->timings.filter_ms);
      plane.v.push_back(s->timings.plane_ms);
      above.v.push_back(s->timings.above_ms);
      cluster.v.push_back(s->timings.cluster_ms);
      segment.v.push_back(s->timings.total_ms());
    } else {
      ++failed;
      std::cerr << "learn" << n << ": " << s.status().message() << "\n";
    }
    const SegmentationScore score = ScoreSegmentation(truth, segments, o.iou);
    by_type[scene->type].Add(score);
    total.Add(score);
    if (!o.json) {
      std::cerr << "learn" << n << " (" << scene->type << "): " << truth.size() << " objects, "
                << segments.size() << " segments, " << score.matched << " matched"
                << (s.ok() ? ", " + std::to_string(static_cast<int>(s->timings.total_ms())) + " ms"
                           : "")
                << "\n";
    }
    if (o.verbose && s.ok()) {
      for (std::size_t f = 0; f < segments.size(); ++f) {
        std::map<std::uint32_t, std::size_t> by_label;  // as labelled (0: invalid, 1-9 table)
        for (std::uint32_t i : segments[f]) ++by_label[scene->labels[i]];
        std::cerr << "  segment " << f << " (" << segments[f].size() << " points):";
        for (const auto& [l, c] : by_label) std::cerr << " label " << l << ": " << c;
        std::cerr << "\n";
      }
      for (std::size_t t = 0; t < truth.size(); ++t) {
        std::cerr << "  object " << t << " (" << truth[t].size() << " points) -> segment "
                  << score.match[t] << "\n";
      }
    }
    if (!s.ok() || !encoder) continue;
    // Objects of box and cylinder scenes, timed as RecognizeScene prepares and encodes them.
    const bool typed = scene->type == "boxes" || scene->type == "cylinders";
    auto t0 = std::chrono::steady_clock::now();
    std::vector<PreparedObject> prepared;
    std::vector<int> truth_of;
    for (std::size_t f = 0; f < s->objects.size(); ++f) {
      StatusOr<PreparedObject> p = PrepareObject(s->objects[f].cloud, ValidationLimits{}, cleanup);
      if (!p.ok()) continue;
      points.v.push_back(static_cast<double>(s->objects[f].cloud.size()));
      prepared.push_back(std::move(p).value());
      truth_of.push_back(static_cast<int>(f));
    }
    prepare.v.push_back(Ms(t0));
    std::vector<const PreparedObject*> batch;
    for (const PreparedObject& p : prepared) batch.push_back(&p);
    t0 = std::chrono::steady_clock::now();
    if (!batch.empty()) (void)encoder->EncodeBatch(batch);
    encode.v.push_back(Ms(t0));
    if (!typed) continue;
    for (std::size_t k = 0; k < prepared.size(); ++k) {
      const int f = truth_of[k];
      const bool matched =
          std::find(score.match.begin(), score.match.end(), f) != score.match.end();
      if (matched) found.push_back({n, scene->type == "boxes" ? "box" : "cylinder", prepared[k]});
    }
  }

  // Recognition: two folds by scene number (even scenes taught, odd asked, then the reverse).
  std::size_t asked = 0, right = 0, unknown = 0, nearest_right = 0;
  std::map<std::string, std::map<std::string, std::size_t>> confusion;
  if (encoder && !found.empty()) {
    const StoredFrames frames = encoder->default_stored_frames();
    const NeighbourRule rule = encoder->default_neighbour_rule();
    for (std::size_t run = 0; run < 2 * o.draws; ++run) {
      const int fold = static_cast<int>(run % 2);
      const std::size_t size_values = o.size_weight > 0 ? 3 : 0;
      InstanceMemory memory(encoder->dimension() + size_values, DistanceKind::kChiSquared,
                            SearchOptions{DescriptorPrecision::kFloat16}, FrameCount(frames),
                            encoder->cue_dimension());
      std::vector<const PreparedObject*> teach, ask;
      std::vector<const Found*> teach_of, ask_of;
      std::vector<const Found*> pool;
      for (const Found& f : found) {
        if ((f.scene % 2) == fold) {
          pool.push_back(&f);
        } else {
          ask.push_back(&f.object);
          ask_of.push_back(&f);
        }
      }
      if (o.teach_per_category > 0) {
        std::mt19937 rng(static_cast<std::uint32_t>(run + 1));
        std::shuffle(pool.begin(), pool.end(), rng);
        std::map<std::string, std::size_t> taken;
        std::erase_if(pool,
                      [&](const Found* f) { return ++taken[f->category] > o.teach_per_category; });
      }
      for (const Found* f : pool) {
        teach.push_back(&f->object);
        teach_of.push_back(f);
      }
      if (teach.empty() || ask.empty()) continue;
      StatusOr<std::vector<Descriptor>> d = EncodeForMemory(teach, frames, *encoder);
      if (!d.ok()) return ScenesUsage(d.status().message());
      for (std::size_t i = 0; i < teach.size(); ++i) {
        memory.Add(i + 1, teach_of[i]->category,
                   WithSize((*d)[i], FrameCount(frames), *teach[i], o.size_weight));
      }
      OpenSetCalibration calibration;
      calibration.Refresh(memory);
      StatusOr<std::vector<Descriptor>> q = encoder->EncodeBatch(ask);
      if (!q.ok()) return ScenesUsage(q.status().message());
      for (std::size_t i = 0; i < ask.size(); ++i)
        (*q)[i] = WithSize((*q)[i], 1, *ask[i], o.size_weight);
      for (std::size_t i = 0; i < ask.size(); ++i) {
        const Classification c =
            ClassifyOpenSet(memory, &calibration, (*q)[i], 3, encoder->default_unknown_distance(),
                            rule.neighbours, rule.vote);
        ++asked;
        right += c.known && c.category == ask_of[i]->category;
        unknown += !c.known;
        const std::string nearest = c.candidates.empty() ? "" : c.candidates.front().category;
        nearest_right += nearest == ask_of[i]->category;
        ++confusion[ask_of[i]->category][c.known ? c.category : "unknown"];
      }
    }
  }

  auto precision = [](const SegmentationScore& s) {
    return s.found ? static_cast<double>(s.matched) / static_cast<double>(s.found) : 0.0;
  };
  auto recall = [](const SegmentationScore& s) {
    return s.truth ? static_cast<double>(s.matched) / static_cast<double>(s.truth) : 0.0;
  };
  const double aia = asked ? static_cast<double>(right) / static_cast<double>(asked) : 0.0;
  if (o.json) {
    nlohmann::json j;
    j["scenes"] = o.scenes.size();
    j["failed"] = failed;
    j["settings"] = {{"plane_voxel", o.scene.plane_voxel},
                     {"plane_distance", o.scene.plane_distance},
                     {"min_height", o.scene.min_height},
                     {"max_height", o.scene.max_height},
                     {"cluster_tolerance", o.scene.cluster_tolerance},
                     {"min_object_points", o.scene.min_object_points},
                     {"min_object_size", o.scene.min_object_size},
                     {"merge_occluded", o.scene.merge_occluded},
                     {"split_stacked", o.scene.split_stacked},
                     {"iou", o.iou}};
    auto score = [&](const SegmentationScore& s) {
      return nlohmann::json{{"truth", s.truth},     {"found", s.found},
                            {"matched", s.matched}, {"precision", precision(s)},
                            {"recall", recall(s)},  {"over", s.over},
                            {"under", s.under}};
    };
    for (const auto& [type, s] : by_type) j["segmentation"][type] = score(s);
    j["segmentation"]["all"] = score(total);
    j["timing_ms"] = {{"filter", filter.mean()},
                      {"plane", plane.mean()},
                      {"above", above.mean()},
                      {"cluster", cluster.mean()},
                      {"segment_p50", segment.quantile(0.5)},
                      {"segment_p90", segment.quantile(0.9)},
                      {"segment_mean", segment.mean()},
                      {"prepare_mean", prepare.mean()},
                      {"encode_mean", encode.mean()}};
    if (encoder) {
      j["recognition"] = {{"asked", asked},
                          {"correct", right},
                          {"unknown", unknown},
                          {"aia", aia},
                          {"nearest_correct", nearest_right},
                          {"confusion", confusion}};
    }
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << std::fixed << std::setprecision(3);
  std::cout << "segmentation at IoU >= " << o.iou << " (" << o.scenes.size() << " scenes, "
            << failed << " refused)\n"
            << "type         objects  segments  matched  precision  recall  over  under\n";
  auto line = [&](const std::string& name, const SegmentationScore& s) {
    std::cout << std::left << std::setw(12) << name << std::right << std::setw(8) << s.truth
              << std::setw(10) << s.found << std::setw(9) << s.matched << std::setw(11)
              << precision(s) << std::setw(8) << recall(s) << std::setw(6) << s.over << std::setw(7)
              << s.under << "\n";
  };
  for (const auto& [type, s] : by_type) line(type, s);
  line("all", total);
  std::cout << std::setprecision(1) << "ms per scene: filter " << filter.mean() << ", plane "
            << plane.mean() << ", above " << above.mean() << ", clusters " << cluster.mean()
            << "; segmentation p50 " << segment.quantile(0.5) << ", p90 " << segment.quantile(0.9);
  if (encoder) {
    std::cout << "; objects' cleanup and frames " << prepare.mean() << ", encoder " << encode.mean()
              << " (" << points.mean() << " points per object)\n";
    std::cout << std::setprecision(3) << "recognition, box vs cylinder across scenes: " << right
              << " of " << asked << " = " << aia << " (" << unknown << " unknown; nearest "
              << "category right " << nearest_right << ")\n";
    for (const auto& [truth, row] : confusion) {
      std::cout << "  " << truth << ":";
      for (const auto& [answer, count] : row) std::cout << " " << answer << " " << count;
      std::cout << "\n";
    }
  } else {
    std::cout << "\n";
  }
  return 0;
}

}  // namespace orthonet
