// orthonet-eval tracks: recognition over tracks of partial views through a live orthonetd. Per
// seed, N train objects of every category are taught, each as what a camera sees of it from one
// random viewpoint on the upper hemisphere (hidden point removal, as a robot meets them); every
// test object is then seen from V random viewpoints, sent in order as one track
// (RecognizeRequest.track_id), and the track's answer is scored after each view. With --known K
// only K categories are taught and the test objects of all are asked: the open-set figures of the
// track's novelty. Through the public API only.
#include <algorithm>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>

#include "auroc.h"
#include "daemon_requests.h"
#include "eval_commands.h"
#include "eval_flags.h"
#include "manifest.h"
#include "orthonet/client/client.h"
#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/geometry/reference_frame.h"
#include "orthonet/core/settings/setting_keys.h"
#include "sensor_variants.h"

namespace orthonet {
namespace {

constexpr const char* kTracksUsage =
    R"(usage: orthonet-eval tracks --target HOST:PORT --manifest FILE [options]

Tracks of partial views through a live orthonetd (Teach, Recognize with track_id; the memory's
categories are forgotten before each seed, so point it at a scratch daemon).

options:
  --target HOST:PORT       the daemon (required)
  --manifest FILE          CSV with columns path, category, split (required)
  --train-per-class N      objects taught per category, one partial view each (default 20)
  --test-per-class M       objects asked per category, one track each (default 10)
  --views V                views per track (default 5)
  --seeds LIST             seeds of the draws and viewpoints (default 1)
  --known K                open set: teach K categories (drawn per seed), ask all (default 0)
  --validation             ask train objects not taught instead of test objects
  --up X,Y,Z               send this up with every cloud (PointCloud.up; needs a daemon with
                           frame_up)
  --json                   print the result as JSON
)";

// After L views: the track's answers, the last view's own, and for the open set the track's
// novelty of known and of new objects.
struct AtLength {
  std::size_t asked = 0, right = 0, unknown = 0, view_right = 0;
  std::size_t known_asked = 0, known_unknown = 0, new_asked = 0, new_unknown = 0;
  std::vector<double> known_novelty, new_novelty;
  // Statistics of the views' own novelties so far (each for its own answer), for comparing
  // how a track's novelty could be fused: mean, min, median, max.
  std::map<std::string, std::vector<double>> known_stat, new_stat;
};

std::map<std::string, double> Stats(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  double sum = 0;
  for (double x : v) sum += x;
  return {{"mean", sum / static_cast<double>(v.size())},
          {"min", v.front()},
          {"median", v[v.size() / 2]},
          {"max", v.back()}};
}

}  // namespace

int TracksCommand(int argc, char** argv) {
  std::string target, manifest;
  std::size_t train_per_class = 20, test_per_class = 10, views = 5, known = 0;
  std::vector<std::uint64_t> seeds = {1};
  std::optional<Eigen::Vector3d> up;
  bool validation = false, json = false;
  auto usage = [](const std::string& e) { return UsageError("tracks", e, kTracksUsage); };
  const std::optional<int> done = ParseFlags(
      argc, argv,
      [&](const std::string& a, const auto& value) -> std::optional<int> {
        if (a == "--target") {
          target = value();
        } else if (a == "--manifest") {
          manifest = value();
        } else if (a == "--train-per-class") {
          train_per_class = FlagNumber<std::size_t>(a, value());
        } else if (a == "--test-per-class") {
          test_per_class = FlagNumber<std::size_t>(a, value());
        } else if (a == "--views") {
          views = FlagNumber<std::size_t>(a, value());
        } else if (a == "--known") {
          known = FlagNumber<std::size_t>(a, value());
        } else if (a == "--seeds") {
          seeds.clear();
          for (const std::string& item : SplitList(value())) {
            seeds.push_back(FlagNumber<std::uint64_t>(a, item));
          }
        } else if (a == "--up") {
          StatusOr<std::optional<Eigen::Vector3d>> parsed = ParseUpDirection(value());
          if (!parsed.ok() || !*parsed) return usage("--up needs X,Y,Z (not all zero)");
          up = **parsed;
        } else if (a == "--validation") {
          validation = true;
        } else if (a == "--json") {
          json = true;
        } else if (a == "--help" || a == "-h") {
          std::cout << kTracksUsage;
          return 0;
        } else {
          return usage("unknown option '" + a + "'");
        }
        return std::nullopt;
      },
      usage);
  if (done) return *done;
  if (target.empty() || manifest.empty()) return usage("--target and --manifest are required");
  if (views == 0 || seeds.empty()) return usage("--views and --seeds need at least 1");

  StatusOr<std::vector<ManifestEntry>> all = ReadManifest(manifest);
  if (!all.ok()) {
    std::cerr << all.status().message() << "\n";
    return 1;
  }
  std::map<std::string, std::vector<const ManifestEntry*>> train, test;
  for (const ManifestEntry& e : *all) {
    if (e.split == "train") train[e.category].push_back(&e);
    if (e.split == "test") test[e.category].push_back(&e);
  }
  ClientOptions options;
  options.timeout = std::chrono::minutes(5);
  options.client_name = "orthonet-eval-tracks";
  Client client(target, options);
  if (!client.WaitForConnected(std::chrono::seconds(30))) {
    std::cerr << "no daemon at " << target << "\n";
    return 1;
  }

  std::map<std::size_t, AtLength> at;  // by views so far
  std::size_t refused = 0, taught_views = 0;
  for (std::uint64_t seed : seeds) {
    std::mt19937_64 rng(seed);
    // Start from an empty memory.
    if (const auto list = client.ListCategories(); list.ok()) {
      for (const auto& c : list.response.categories()) client.ForgetCategory(c.name());
    }
    std::vector<std::string> categories;
    for (const auto& [c, entries] : train) categories.push_back(c);
    std::vector<std::string> taught = categories;
    if (known > 0 && known < categories.size()) {
      std::shuffle(taught.begin(), taught.end(), rng);
      taught.resize(known);
    }
    const std::set<std::string> is_known(taught.begin(), taught.end());
    std::vector<std::pair<std::string, const ManifestEntry*>> asked;
    for (const std::string& c : categories) {
      std::vector<const ManifestEntry*> pool = train[c];
      std::shuffle(pool.begin(), pool.end(), rng);
      const std::size_t n = std::min(train_per_class, pool.size());
      if (is_known.count(c)) {
        for (std::size_t begin = 0; begin < n; begin += 32) {
          std::vector<v1::PointCloud> batch;
          for (std::size_t k = begin; k < std::min(n, begin + 32); ++k) {
            StatusOr<PointCloud> cloud = LoadPcdFile(pool[k]->path);
            if (!cloud.ok()) {
              std::cerr << cloud.status().message() << "\n";
              return 1;
            }
            batch.push_back(CloudToProto(SeenFromAbove(*cloud, rng), up));
          }
          const auto r = client.Teach(c, batch);
          if (!r.ok()) {
            std::cerr << "Teach " << c << ": " << r.status.error_message() << "\n";
            return 1;
          }
          taught_views += r.response.stored_views();
        }
      }
      std::vector<const ManifestEntry*> questions;
      if (validation) {
        questions.assign(pool.begin() + static_cast<std::ptrdiff_t>(n), pool.end());
      } else {
        questions = test[c];
        std::shuffle(questions.begin(), questions.end(), rng);
      }
      questions.resize(std::min(questions.size(), test_per_class));
      for (const ManifestEntry* e : questions) asked.emplace_back(c, e);
    }
    for (std::size_t q = 0; q < asked.size(); ++q) {
      const auto& [category, entry] = asked[q];
      StatusOr<PointCloud> cloud = LoadPcdFile(entry->path);
      if (!cloud.ok()) {
        std::cerr << cloud.status().message() << "\n";
        return 1;
      }
      const std::string track = "eval-tracks-" + std::to_string(seed) + "-" + std::to_string(q);
      const bool is_new = !is_known.count(category);
      std::vector<double> own;
      for (std::size_t v = 1; v <= views; ++v) {
        const auto r = client.RecognizeInTrack(CloudToProto(SeenFromAbove(*cloud, rng), up), track);
        AtLength& a = at[v];
        ++a.asked;
        if (!r.ok()) {
          ++refused;
          continue;
        }
        const auto& t = r.response.track();
        if (!is_new) {
          if (t.known() && t.category() == category) ++a.right;
          if (!t.known()) ++a.unknown;
          if (r.response.known() && r.response.category() == category) ++a.view_right;
        }
        (is_new ? a.new_asked : a.known_asked) += 1;
        if (!t.known()) (is_new ? a.new_unknown : a.known_unknown) += 1;
        (is_new ? a.new_novelty : a.known_novelty).push_back(t.novelty());
        own.push_back(r.response.novelty());
        for (const auto& [name, value] : Stats(own)) {
          (is_new ? a.new_stat : a.known_stat)[name].push_back(value);
        }
      }
    }
    if (!json) std::cerr << "seed " << seed << " done\n";
  }

  nlohmann::json out = {{"train_per_class", train_per_class},
                        {"test_per_class", test_per_class},
                        {"views", views},
                        {"known", known},
                        {"seeds", seeds},
                        {"validation", validation},
                        {"taught_views", taught_views},
                        {"refused", refused}};
  for (const auto& [v, a] : at) {
    const double known_asked = static_cast<double>(a.known_asked);
    nlohmann::json row = {{"accuracy", known_asked ? double(a.right) / known_asked : 0.0},
                          {"view_accuracy", known_asked ? double(a.view_right) / known_asked : 0.0},
                          {"known_asked", a.known_asked},
                          {"known_unknown", a.known_unknown}};
    if (a.new_asked > 0) {
      row["new_asked"] = a.new_asked;
      row["new_unknown"] = a.new_unknown;
      row["auroc_novelty"] = Auroc(a.new_novelty, a.known_novelty);
      // The best the novelty could do at 5% of known objects turned away: the share of new
      // ones above the known ones' 0.95 quantile (a threshold chosen on the answers, a ceiling).
      std::vector<double> k = a.known_novelty;
      std::sort(k.begin(), k.end());
      if (!k.empty()) {
        const double q95 = k[std::min(k.size() - 1, static_cast<std::size_t>(0.95 * k.size()))];
        std::size_t above = 0;
        for (double n : a.new_novelty) above += n > q95;
        row["new_above_known_q95"] = double(above) / double(a.new_novelty.size());
      }
      for (const auto& [name, values] : a.new_stat) {
        row["auroc_views_" + name] = Auroc(values, a.known_stat.at(name));
      }
    }
    out["after"][std::to_string(v)] = row;
  }
  if (json) {
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::cout << std::fixed << std::setprecision(3);
  for (const auto& [v, a] : at) {
    const double k = static_cast<double>(a.known_asked);
    std::cout << "after " << v << " view(s): track " << (k ? double(a.right) / k : 0.0)
              << ", that view alone " << (k ? double(a.view_right) / k : 0.0)
              << ", known answered unknown " << a.known_unknown << "/" << a.known_asked;
    if (a.new_asked) {
      std::cout << ", new answered unknown " << a.new_unknown << "/" << a.new_asked << ", AUROC "
                << Auroc(a.new_novelty, a.known_novelty);
    }
    std::cout << "\n";
  }
  return 0;
}

}  // namespace orthonet
