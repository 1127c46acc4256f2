// orthonet-eval rgbd: real Kinect colour + depth crops (the UW RGB-D Object Dataset's files, as
// ../shared/datasets/wrgbd_dev holds them) sent to a live orthonetd as DepthImage requests with
// their mask and colour, split by instance as a robot meets new objects: per fold one instance of
// every category is held out, the others are taught (every frame, or N drawn frames per
// category), and every frame of the held-out instances is asked. Through the public API only.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "daemon_agent.h"
#include "eval_commands.h"
#include "eval_flags.h"
#include "orthonet/client/client.h"
#include "orthonet/core/settings/setting_keys.h"

namespace orthonet {
namespace {

constexpr const char* kRgbdUsage = R"(usage: orthonet-eval rgbd --target HOST:PORT [options]

Recognition of real colour + depth crops through a live orthonetd (Teach, Recognize; the
categories apple and ball are forgotten before each fold, so point it at a scratch daemon).
Folds: every way of holding out one instance per category; the rest are taught.

options:
  --target HOST:PORT       the daemon (required)
  --dataset DIR            default ../shared/datasets/wrgbd_dev/rgbd-dataset
  --per-category N         teach N frames per category drawn from the taught instances
                           (default 0: every frame)
  --draws D                draws of the N frames per fold (default 5; 1 when N is 0)
  --no-colour              send the depth and mask only (no rgb)
  --tracks L1,L2,...       also send the held-out frames as tracks (RecognizeRequest.track_id):
                           each video's frames in turntable order, in runs of the largest L;
                           reports the track's answer after L1, L2, ... frames
  --teach-track K          teach per category one run of K consecutive frames of one video of a
                           taught instance, as a track (Teach by track_id: its key views)
                           instead of --per-category drawn frames
  --teach-whole-track      with --teach-track: teach all K frames as views instead
  --name-objects           teach each instance's frames as one named object (TeachRequest.object,
                           the instance's name), as a teacher who knows which object it shows
  --tracks-only            with --tracks: skip the pass that asks every frame on its own
  --json                   print the result as JSON
)";

struct Frame {
  std::string category, instance, stem;  // stem: path without the _crop.png
  int video = 0, number = 0;             // the file name's last two numbers
};

// "<category>_<instance>_<video>_<frame>": the last two numbers.
void ParseVideoAndNumber(Frame& f) {
  const std::string name = std::filesystem::path(f.stem).filename().string();
  const std::size_t last = name.rfind('_');
  const std::size_t before = last == std::string::npos ? last : name.rfind('_', last - 1);
  if (before == std::string::npos) return;
  f.video = std::atoi(name.substr(before + 1, last - before - 1).c_str());
  f.number = std::atoi(name.substr(last + 1).c_str());
}

// Consecutive runs (turntable order) of at most `length` frames of each video of the instances
// `held_out` names.
std::vector<std::vector<const Frame*>> Runs(const std::vector<Frame>& frames,
                                            const std::map<std::string, std::string>& held_out,
                                            std::size_t length) {
  std::map<std::pair<std::string, int>, std::vector<const Frame*>> videos;
  for (const Frame& f : frames) {
    if (f.instance == held_out.at(f.category)) videos[{f.instance, f.video}].push_back(&f);
  }
  std::vector<std::vector<const Frame*>> runs;
  for (auto& [key, v] : videos) {
    (void)key;
    std::sort(v.begin(), v.end(),
              [](const Frame* a, const Frame* b) { return a->number < b->number; });
    for (std::size_t begin = 0; begin < v.size(); begin += length) {
      runs.emplace_back(
          v.begin() + static_cast<std::ptrdiff_t>(begin),
          v.begin() + static_cast<std::ptrdiff_t>(std::min(v.size(), begin + length)));
    }
  }
  return runs;
}

std::vector<Frame> ListFrames(const std::filesystem::path& root) {
  std::vector<Frame> frames;
  for (const auto& cat : std::filesystem::directory_iterator(root)) {
    if (!cat.is_directory()) continue;
    for (const auto& inst : std::filesystem::directory_iterator(cat.path())) {
      if (!inst.is_directory()) continue;
      for (const auto& f : std::filesystem::directory_iterator(inst.path())) {
        const std::string name = f.path().filename().string();
        const std::string suffix = "_crop.png";
        if (name.size() <= suffix.size() ||
            name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
          continue;
        }
        const std::string stem = f.path().string();
        frames.push_back({cat.path().filename().string(), inst.path().filename().string(),
                          stem.substr(0, stem.size() - suffix.size())});
        ParseVideoAndNumber(frames.back());
      }
    }
  }
  std::sort(frames.begin(), frames.end(),
            [](const Frame& a, const Frame& b) { return a.stem < b.stem; });
  return frames;
}

// The frame as DepthImage (the dataset's depthToCloud.m intrinsics, its README).
StatusOr<v1::PointCloud> LoadFrame(const Frame& f, bool colour) {
  const cv::Mat rgb = cv::imread(f.stem + "_crop.png", cv::IMREAD_COLOR);
  const cv::Mat depth = cv::imread(f.stem + "_depthcrop.png", cv::IMREAD_UNCHANGED);
  const cv::Mat mask = cv::imread(f.stem + "_maskcrop.png", cv::IMREAD_GRAYSCALE);
  if (depth.empty() || depth.type() != CV_16UC1 || mask.empty() || mask.size() != depth.size()) {
    return InvalidArgument(f.stem + ": missing or unreadable depth or mask crop");
  }
  std::ifstream loc(f.stem + "_loc.txt");
  int x = 0, y = 0;
  char comma = 0;
  if (!(loc >> x >> comma >> y)) return InvalidArgument(f.stem + "_loc.txt: not x,y");
  v1::PointCloud cloud;
  v1::DepthImage* d = cloud.mutable_depth();
  d->set_width(static_cast<std::uint32_t>(depth.cols));
  d->set_height(static_cast<std::uint32_t>(depth.rows));
  d->set_encoding("16UC1");
  d->set_data(std::string(reinterpret_cast<const char*>(depth.data), depth.total() * 2));
  d->set_fx(570.3);
  d->set_fy(570.3);
  d->set_cx(320);
  d->set_cy(240);
  d->set_crop_x(static_cast<std::uint32_t>(x));
  d->set_crop_y(static_cast<std::uint32_t>(y));
  d->set_mask(std::string(reinterpret_cast<const char*>(mask.data), mask.total()));
  if (colour && !rgb.empty() && rgb.size() == depth.size()) {
    cv::Mat converted;
    cv::cvtColor(rgb, converted, cv::COLOR_BGR2RGB);
    d->set_rgb(std::string(reinterpret_cast<const char*>(converted.data), converted.total() * 3));
  }
  return cloud;
}

struct Tally {
  std::size_t asked = 0, right = 0, unknown = 0, refused = 0;
  double accuracy() const { return asked ? double(right) / double(asked) : 0; }
};

}  // namespace

int RgbdCommand(int argc, char** argv) {
  std::string target, dataset = "../shared/datasets/wrgbd_dev/rgbd-dataset";
  std::size_t per_category = 0, draws = 0, teach_track = 0;
  std::vector<std::size_t> track_lengths;
  bool colour = true, json = false, teach_whole_track = false, tracks_only = false,
       name_objects = false;
  auto usage = [](const std::string& e) { return UsageError("rgbd", e, kRgbdUsage); };
  const std::optional<int> done = ParseFlags(
      argc, argv,
      [&](const std::string& a, const auto& value) -> std::optional<int> {
        if (a == "--target") {
          target = value();
        } else if (a == "--dataset") {
          dataset = value();
        } else if (a == "--per-category") {
          per_category = FlagNumber<std::size_t>(a, value());
        } else if (a == "--draws") {
          draws = FlagNumber<std::size_t>(a, value());
        } else if (a == "--tracks") {
          for (const std::string& item : SplitList(value())) {
            std::size_t n = 0;
            if (Status s = settings::ParseNumber(a, item, n); !s.ok() || n == 0) {
              return usage("--tracks needs lengths >= 1, e.g. 1,3,5,10");
            }
            track_lengths.push_back(n);
          }
          std::sort(track_lengths.begin(), track_lengths.end());
        } else if (a == "--teach-track") {
          teach_track = FlagNumber<std::size_t>(a, value());
        } else if (a == "--tracks-only") {
          tracks_only = true;
        } else if (a == "--teach-whole-track") {
          teach_whole_track = true;
        } else if (a == "--name-objects") {
          name_objects = true;
        } else if (a == "--no-colour") {
          colour = false;
        } else if (a == "--json") {
          json = true;
        } else if (a == "--help" || a == "-h") {
          std::cout << kRgbdUsage;
          return 0;
        } else {
          return usage("unknown option '" + a + "'");
        }
        return std::nullopt;
      },
      usage);
  if (done) return *done;
  if (target.empty()) return usage("--target is required");
  if (draws == 0) draws = per_category == 0 && teach_track == 0 ? 1 : 5;
  if (teach_track > 0 && per_category > 0) return usage("give --per-category or --teach-track");

  const std::vector<Frame> frames = ListFrames(dataset);
  std::map<std::string, std::set<std::string>> instances;
  for (const Frame& f : frames) instances[f.category].insert(f.instance);
  if (instances.size() < 2) {
    std::cerr << dataset << ": needs at least two categories of frames\n";
    return 1;
  }
  std::map<std::string, v1::PointCloud> clouds;
  for (const Frame& f : frames) {
    StatusOr<v1::PointCloud> c = LoadFrame(f, colour);
    if (!c.ok()) {
      std::cerr << c.status().message() << "\n";
      return 1;
    }
    clouds[f.stem] = std::move(*c);
  }

  // Folds: every choice of one held-out instance per category.
  std::vector<std::map<std::string, std::string>> folds(1);
  for (const auto& [category, names] : instances) {
    std::vector<std::map<std::string, std::string>> next;
    for (const auto& fold : folds) {
      for (const std::string& n : names) {
        auto f = fold;
        f[category] = n;
        next.push_back(std::move(f));
      }
    }
    folds = std::move(next);
  }

  ClientOptions options;
  options.timeout = std::chrono::minutes(5);
  options.client_name = "orthonet-eval-rgbd";
  Client client(target, options);
  if (!client.WaitForConnected(std::chrono::seconds(30))) {
    std::cerr << "no daemon at " << target << "\n";
    return 1;
  }
  Tally total;
  std::vector<double> per_draw;
  // Per track length: the track's answers after that many frames, and the last view's own.
  struct TrackTally {
    std::size_t asked = 0, right = 0, unknown = 0, view_right = 0;
  };
  std::map<std::size_t, TrackTally> by_length;
  std::size_t stored_views = 0, teachings = 0;
  std::map<std::string, Tally> per_instance;
  for (std::size_t fi = 0; fi < folds.size(); ++fi) {
    for (std::size_t draw = 0; draw < draws; ++draw) {
      std::mt19937 rng(static_cast<std::uint32_t>(1000 * draw + fi + 1));
      Tally tally;
      for (const auto& [category, names] : instances) {
        (void)names;
        client.ForgetCategory(category);  // NOT_FOUND when not taught yet: fine
        std::vector<const Frame*> taught;
        for (const Frame& f : frames) {
          if (f.category == category && f.instance != folds[fi].at(category)) taught.push_back(&f);
        }
        if (teach_track > 0) {
          // One run of consecutive frames of one video of one taught instance.
          std::map<std::pair<std::string, int>, std::vector<const Frame*>> videos;
          for (const Frame* f : taught) videos[{f->instance, f->video}].push_back(f);
          auto v = videos.begin();
          std::advance(v, std::uniform_int_distribution<std::size_t>(0, videos.size() - 1)(rng));
          std::vector<const Frame*>& run = v->second;
          std::sort(run.begin(), run.end(),
                    [](const Frame* a, const Frame* b) { return a->number < b->number; });
          const std::size_t k = std::min(teach_track, run.size());
          const std::size_t start =
              std::uniform_int_distribution<std::size_t>(0, run.size() - k)(rng);
          taught.assign(run.begin() + static_cast<std::ptrdiff_t>(start),
                        run.begin() + static_cast<std::ptrdiff_t>(start + k));
          if (!teach_whole_track) {
            const std::string id =
                "eval-teach-" + category + "-" + std::to_string(fi) + "-" + std::to_string(draw);
            for (const Frame* f : taught) {
              if (const auto r = client.RecognizeInTrack(clouds.at(f->stem), id); !r.ok()) {
                std::cerr << "Recognize " << f->stem << ": " << r.status.error_message() << "\n";
                return 1;
              }
            }
            const auto r = client.TeachTrack(category, id);
            if (!r.ok()) {
              std::cerr << "Teach by track " << category << ": " << r.status.error_message()
                        << "\n";
              return 1;
            }
            stored_views += r.response.stored_views();
            ++teachings;
            continue;
          }
        } else if (per_category > 0 && per_category < taught.size()) {
          std::shuffle(taught.begin(), taught.end(), rng);
          taught.resize(per_category);
        }
        // Teach in batches: one request holds at most a few dozen views (of one instance when
        // they are named).
        if (name_objects) {
          std::stable_sort(taught.begin(), taught.end(), [](const Frame* a, const Frame* b) {
            return a->instance < b->instance;
          });
        }
        for (std::size_t begin = 0, end = 0; begin < taught.size(); begin = end) {
          std::vector<v1::PointCloud> views;
          for (end = begin; end < std::min(taught.size(), begin + 32) &&
                            (!name_objects || taught[end]->instance == taught[begin]->instance);
               ++end) {
            views.push_back(clouds.at(taught[end]->stem));
          }
          const auto r = name_objects ? client.TeachObject(category, taught[begin]->instance, views)
                                      : client.Teach(category, views);
          if (!r.ok()) {
            std::cerr << "Teach " << category << ": " << r.status.error_message() << "\n";
            return 1;
          }
          stored_views += r.response.stored_views();
        }
        if (teach_track == 0 || teach_whole_track) ++teachings;
      }
      if (!track_lengths.empty()) {
        for (const auto& run : Runs(frames, folds[fi], track_lengths.back())) {
          const std::string id = "eval-" + std::to_string(fi) + "-" + std::to_string(draw) + "-" +
                                 run.front()->stem.substr(run.front()->stem.rfind('/') + 1);
          for (std::size_t n = 0; n < run.size(); ++n) {
            const auto r = client.RecognizeInTrack(clouds.at(run[n]->stem), id);
            const auto at = std::find(track_lengths.begin(), track_lengths.end(), n + 1);
            if (at == track_lengths.end()) continue;
            TrackTally& t = by_length[n + 1];
            ++t.asked;
            if (!r.ok()) continue;
            const auto& track = r.response.track();
            if (!track.known()) {
              ++t.unknown;
            } else if (track.category() == run[n]->category) {
              ++t.right;
            }
            if (r.response.known() && r.response.category() == run[n]->category) ++t.view_right;
          }
        }
      }
      for (const Frame& f : frames) {
        if (tracks_only && !track_lengths.empty()) break;
        if (f.instance != folds[fi].at(f.category)) continue;
        const auto r = client.Recognize(clouds.at(f.stem));
        Tally& t = per_instance[f.instance];
        for (Tally* x : {&tally, &t}) {
          ++x->asked;
          if (!r.ok()) {
            ++x->refused;
          } else if (!r.response.known()) {
            ++x->unknown;
          } else if (r.response.category() == f.category) {
            ++x->right;
          }
        }
      }
      per_draw.push_back(tally.accuracy());
      total.asked += tally.asked;
      total.right += tally.right;
      total.unknown += tally.unknown;
      total.refused += tally.refused;
      if (!json) {
        std::cerr << "fold " << fi + 1 << "/" << folds.size() << " draw " << draw + 1 << ": "
                  << tally.right << "/" << tally.asked << " right, " << tally.unknown
                  << " unknown\n";
      }
    }
  }
  double mean = 0;
  for (double a : per_draw) mean += a;
  mean /= static_cast<double>(per_draw.size());
  const auto [lo, hi] = std::minmax_element(per_draw.begin(), per_draw.end());
  if (json) {
    nlohmann::json out = {{"per_category", per_category}, {"draws", draws},
                          {"folds", folds.size()},        {"colour", colour},
                          {"mean_accuracy", mean},        {"min_accuracy", *lo},
                          {"max_accuracy", *hi},          {"asked", total.asked},
                          {"right", total.right},         {"unknown", total.unknown},
                          {"refused", total.refused}};
    for (const auto& [name, t] : per_instance) {
      out["instances"][name] = {{"asked", t.asked}, {"right", t.right}, {"unknown", t.unknown}};
    }
    out["teach_track"] = teach_track;
    out["teach_whole_track"] = teach_whole_track;
    out["name_objects"] = name_objects;
    out["stored_views_per_category"] = teachings ? double(stored_views) / double(teachings) : 0.0;
    for (const auto& [n, t] : by_length) {
      out["tracks"][std::to_string(n)] = {
          {"asked", t.asked},
          {"right", t.right},
          {"unknown", t.unknown},
          {"accuracy", t.asked ? double(t.right) / double(t.asked) : 0.0},
          {"view_accuracy", t.asked ? double(t.view_right) / double(t.asked) : 0.0}};
    }
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::cout << std::fixed << std::setprecision(3) << "taught "
            << (per_category ? std::to_string(per_category) + " per category" : "every frame")
            << ", rgb " << (colour ? "sent" : "not sent") << ": mean accuracy " << mean << " (min "
            << *lo << ", max " << *hi << ") over " << per_draw.size() << " fold draws; "
            << total.unknown << " of " << total.asked << " known objects answered unknown, "
            << total.refused << " refused\n";
  for (const auto& [name, t] : per_instance) {
    std::cout << "  " << name << ": " << t.right << "/" << t.asked << " right, " << t.unknown
              << " unknown\n";
  }
  std::cout << "stored views per category taught: "
            << (teachings ? double(stored_views) / double(teachings) : 0.0) << "\n";
  for (const auto& [n, t] : by_length) {
    std::cout << "  track after " << n << " frame(s): " << t.right << "/" << t.asked << " right ("
              << (t.asked ? double(t.right) / double(t.asked) : 0.0) << "), " << t.unknown
              << " unknown; that frame alone " << t.view_right << "/" << t.asked << "\n";
  }
  return 0;
}

}  // namespace orthonet
