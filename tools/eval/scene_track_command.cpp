// orthonet-eval scene-track: objects followed across the frames of a camera stream through a live
// orthonetd (RecognizeScene with stream_id and world_from_camera). A sequence is made from a real
// labelled mOSD frame: the camera moves by known poses (a turn about the scene's centre and a
// sideways step per frame), every point gets the sensor's noise, one object is taken away part
// way and another only put on the table part way. Each frame's objects are matched to the ground
// truth by their points (IoU >= 0.5) and the CLEAR-MOT counts are reported: misses, false
// positives, identity switches and fragmentations, MOTA.
#include <Eigen/Geometry>

#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>

#include "daemon_requests.h"
#include "eval_commands.h"
#include "eval_flags.h"
#include "labelled_scene.h"
#include "orthonet/client/client.h"
#include "orthonet/core/settings/setting_keys.h"

namespace orthonet {
namespace {

constexpr const char* kSceneTrackUsage =
    R"(usage: orthonet-eval scene-track --target HOST:PORT [options]

A camera stream made from one labelled mOSD frame, sent to a live orthonetd as RecognizeScene
with stream_id and world_from_camera; CLEAR-MOT counts of the objects' track_ids.

options:
  --target HOST:PORT       the daemon (required)
  --dataset DIR            default ../shared/datasets/mosd/learn
  --scene N                the frame learnN.pcd (default 0)
  --frames F               frames in the sequence (default 10)
  --turn-deg D             the camera turns D degrees about the scene's centre per frame
                           (default 2)
  --step-cm S              and steps S cm sideways per frame (default 1)
  --pan-deg P              and pans P degrees about its own vertical axis per frame, as a
                           robot's head turning (default 0)
  --noise-mm M             Gaussian noise along each point's ray from the camera (a depth
                           sensor's), sigma M mm (default 2), on top of the frame's own
  --remove-at K            the first ground-truth object is taken away from frame K on
                           (default 6; 0: never)
  --add-at K               the second is put on the table at frame K (default 3; 0: always there)
  --no-pose                send no world_from_camera (the daemon takes the camera as still)
  --stream ID              the stream_id (default eval-scene-track)
  --json                   print the result as JSON
)";

double Iou(const std::vector<std::uint32_t>& a, const std::vector<std::uint32_t>& b) {
  std::size_t i = 0, j = 0, both = 0;
  while (i < a.size() && j < b.size()) {
    if (a[i] == b[j]) {
      ++both, ++i, ++j;
    } else if (a[i] < b[j]) {
      ++i;
    } else {
      ++j;
    }
  }
  const std::size_t any = a.size() + b.size() - both;
  return any ? double(both) / double(any) : 0.0;
}

}  // namespace

int SceneTrackCommand(int argc, char** argv) {
  std::string target, dataset = "../shared/datasets/mosd/learn", stream = "eval-scene-track";
  std::size_t scene_number = 0, frames = 10, remove_at = 6, add_at = 3;
  double turn_deg = 2, step_cm = 1, pan_deg = 0, noise_mm = 2;
  bool pose = true, json = false;
  auto usage = [](const std::string& e) { return UsageError("scene-track", e, kSceneTrackUsage); };
  const std::optional<int> done = ParseFlags(
      argc, argv,
      [&](const std::string& a, const auto& value) -> std::optional<int> {
        if (a == "--target") {
          target = value();
        } else if (a == "--dataset") {
          dataset = value();
        } else if (a == "--stream") {
          stream = value();
        } else if (a == "--scene") {
          scene_number = FlagNumber<std::size_t>(a, value());
        } else if (a == "--frames") {
          frames = FlagNumber<std::size_t>(a, value());
        } else if (a == "--turn-deg") {
          turn_deg = FlagNumber<double>(a, value());
        } else if (a == "--step-cm") {
          step_cm = FlagNumber<double>(a, value());
        } else if (a == "--pan-deg") {
          pan_deg = FlagNumber<double>(a, value());
        } else if (a == "--noise-mm") {
          noise_mm = FlagNumber<double>(a, value());
        } else if (a == "--remove-at") {
          remove_at = FlagNumber<std::size_t>(a, value());
        } else if (a == "--add-at") {
          add_at = FlagNumber<std::size_t>(a, value());
        } else if (a == "--no-pose") {
          pose = false;
        } else if (a == "--json") {
          json = true;
        } else if (a == "--help" || a == "-h") {
          std::cout << kSceneTrackUsage;
          return 0;
        } else {
          return usage("unknown option '" + a + "'");
        }
        return std::nullopt;
      },
      usage);
  if (done) return *done;
  if (target.empty()) return usage("--target is required");

  const std::string path = dataset + "/learn" + std::to_string(scene_number) + ".pcd";
  StatusOr<LabelledScene> scene = LoadMosdScene(path, static_cast<int>(scene_number));
  if (!scene.ok()) {
    std::cerr << scene.status().message() << "\n";
    return 1;
  }
  const std::vector<std::vector<std::uint32_t>> truth = GroundTruthObjects(*scene);
  if (truth.size() < 2) {
    std::cerr << path << ": needs two or more labelled objects\n";
    return 1;
  }
  // The scene's centre: the mean of its objects' points.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  std::size_t counted = 0;
  for (const auto& object : truth) {
    for (std::uint32_t i : object) centre += scene->cloud.points[i].cast<double>(), ++counted;
  }
  centre /= static_cast<double>(counted);

  ClientOptions options;
  options.timeout = std::chrono::minutes(2);
  options.client_name = "orthonet-eval-scene-track";
  Client client(target, options);
  if (!client.WaitForConnected(std::chrono::seconds(30))) {
    std::cerr << "no daemon at " << target << "\n";
    return 1;
  }
  std::mt19937_64 rng(scene_number + 1);
  const std::size_t removed = 0, added = 1;
  std::size_t gt = 0, misses = 0, false_positives = 0, switches = 0, fragmentations = 0,
              matches = 0;
  std::vector<std::string> last_id(truth.size());      // the id each object was last matched to
  std::vector<bool> was_matched(truth.size(), false);  // in the previous frame it was present
  std::vector<std::set<std::string>> ids_of(truth.size());
  std::set<std::string> ids_after_removal, ids_before_add;
  nlohmann::json per_frame = nlohmann::json::array();
  for (std::size_t k = 0; k < frames; ++k) {
    std::vector<bool> present(truth.size(), true);
    if (remove_at > 0 && k >= remove_at) present[removed] = false;
    if (add_at > 0 && k < add_at) present[added] = false;
    std::vector<bool> hidden(scene->cloud.points.size(), false);
    for (std::size_t t = 0; t < truth.size(); ++t) {
      if (!present[t]) {
        for (std::uint32_t i : truth[t]) hidden[i] = true;
      }
    }
    const double kd = static_cast<double>(k);
    const Eigen::Isometry3d world_from_camera =
        Eigen::Translation3d(centre) *
        Eigen::AngleAxisd(kd * turn_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()) *
        Eigen::Translation3d(-centre) * Eigen::Translation3d(kd * step_cm / 100.0, 0, 0) *
        Eigen::AngleAxisd(kd * pan_deg * M_PI / 180.0, Eigen::Vector3d::UnitY());
    v1::RecognizeSceneRequest req;
    *req.mutable_cloud() =
        MovedFrame(scene->cloud, world_from_camera.inverse(), hidden, noise_mm / 1000.0, &rng);
    req.mutable_options()->set_return_indices(true);
    req.mutable_options()->set_max_objects(10);
    req.set_stream_id(stream);
    if (pose) SetTransform(world_from_camera, req.mutable_world_from_camera());
    const auto r = client.RecognizeScene(req);
    if (!r.ok()) {
      std::cerr << "RecognizeScene frame " << k << ": " << r.status.error_message() << "\n";
      return 1;
    }
    // One to one by IoU >= 0.5 (segments overlap at most one object that much).
    std::vector<bool> hyp_used(static_cast<std::size_t>(r.response.objects_size()), false);
    nlohmann::json frame = {{"frame", k}, {"objects", r.response.objects_size()}};
    for (std::size_t t = 0; t < truth.size(); ++t) {
      if (!present[t]) continue;
      ++gt;
      int best = -1;
      double best_iou = 0.5;
      for (int h = 0; h < r.response.objects_size(); ++h) {
        const auto& idx = r.response.objects(h).indices();
        const double iou = Iou(truth[t], std::vector<std::uint32_t>(idx.begin(), idx.end()));
        if (!hyp_used[static_cast<std::size_t>(h)] && iou >= best_iou) {
          best_iou = iou;
          best = h;
        }
      }
      if (best < 0) {
        ++misses;
        was_matched[t] = false;
        continue;
      }
      hyp_used[static_cast<std::size_t>(best)] = true;
      ++matches;
      const std::string& id = r.response.objects(best).track_id();
      if (!last_id[t].empty() && id != last_id[t]) ++switches;
      if (!last_id[t].empty() && !was_matched[t]) ++fragmentations;
      last_id[t] = id;
      was_matched[t] = true;
      ids_of[t].insert(id);
      frame["truth_" + std::to_string(t)] = id;
    }
    for (int h = 0; h < r.response.objects_size(); ++h) {
      if (!hyp_used[static_cast<std::size_t>(h)]) ++false_positives;
      const std::string& id = r.response.objects(h).track_id();
      if (remove_at > 0 && k >= remove_at) ids_after_removal.insert(id);
      if (add_at > 0 && k < add_at) ids_before_add.insert(id);
    }
    per_frame.push_back(frame);
  }
  const double mota = gt ? 1.0 - double(misses + false_positives + switches) / double(gt) : 0.0;
  // The removed object's ids no longer come back; the added one's id is new.
  bool removed_gone = true, added_new = true;
  for (const std::string& id : ids_of[removed]) removed_gone &= !ids_after_removal.count(id);
  for (const std::string& id : ids_of[added]) added_new &= !ids_before_add.count(id);
  nlohmann::json out = {{"scene", scene_number},
                        {"frames", frames},
                        {"objects", truth.size()},
                        {"pose", pose},
                        {"turn_deg", turn_deg},
                        {"step_cm", step_cm},
                        {"noise_mm", noise_mm},
                        {"ground_truth", gt},
                        {"matches", matches},
                        {"misses", misses},
                        {"false_positives", false_positives},
                        {"id_switches", switches},
                        {"fragmentations", fragmentations},
                        {"mota", mota},
                        {"removed_object_gone", removed_gone},
                        {"added_object_new_id", added_new},
                        {"per_frame", per_frame}};
  for (std::size_t t = 0; t < truth.size(); ++t) {
    out["ids_per_object"].push_back(std::vector<std::string>(ids_of[t].begin(), ids_of[t].end()));
  }
  if (json) {
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::cout << std::fixed << std::setprecision(3) << path << ", " << frames << " frames, "
            << truth.size() << " objects, camera " << (pose ? "pose sent" : "pose not sent") << ": "
            << matches << "/" << gt << " matched, " << misses << " missed, " << false_positives
            << " false positives, " << switches << " id switches, " << fragmentations
            << " fragmentations, MOTA " << mota << "; removed object "
            << (removed_gone ? "gone" : "still reported") << ", added object "
            << (added_new ? "has a new id" : "took an old id") << "\n";
  for (std::size_t t = 0; t < truth.size(); ++t) {
    std::cout << "  object " << t << ":";
    for (const std::string& id : ids_of[t]) std::cout << " " << id;
    std::cout << "\n";
  }
  return 0;
}

}  // namespace orthonet
