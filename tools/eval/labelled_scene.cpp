#include "labelled_scene.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <map>

namespace orthonet {

std::string MosdSceneType(int number) {
  if (number <= 16) return "boxes";
  if (number <= 24) return "stacked";
  if (number <= 32) return "occluded";
  return "cylinders";
}

StatusOr<LabelledScene> LoadMosdScene(const std::string& path, int number) {
  pcl::PointCloud<pcl::PointXYZRGBL> pc;
  if (pcl::io::loadPCDFile(path, pc) < 0) return NotFound("cannot read PCD file " + path);
  LabelledScene scene;
  scene.type = MosdSceneType(number);
  scene.cloud.width = pc.width;
  scene.cloud.height = pc.height;
  scene.cloud.frame_id = path;
  scene.cloud.points.reserve(pc.size());
  scene.cloud.rgb.reserve(pc.size());
  scene.labels.reserve(pc.size());
  for (const auto& p : pc) {
    scene.cloud.points.emplace_back(p.x, p.y, p.z);
    scene.cloud.rgb.push_back({p.r, p.g, p.b});
    scene.labels.push_back(p.label);
  }
  return scene;
}

std::vector<std::vector<std::uint32_t>> GroundTruthObjects(const LabelledScene& scene) {
  std::map<std::uint32_t, std::vector<std::uint32_t>> by_object;
  for (std::size_t i = 0; i < scene.labels.size(); ++i) {
    const std::uint32_t l = scene.labels[i];
    if (l >= 20 && scene.cloud.points[i].allFinite()) {
      by_object[l / 10].push_back(static_cast<std::uint32_t>(i));
    }
  }
  std::vector<std::vector<std::uint32_t>> out;
  for (auto& [id, idx] : by_object) out.push_back(std::move(idx));
  return out;
}

void SegmentationScore::Add(const SegmentationScore& o) {
  truth += o.truth;
  found += o.found;
  matched += o.matched;
  over += o.over;
  under += o.under;
}

SegmentationScore ScoreSegmentation(const std::vector<std::vector<std::uint32_t>>& truth,
                                    const std::vector<std::vector<std::uint32_t>>& found,
                                    double iou_threshold) {
  SegmentationScore s;
  s.truth = truth.size();
  s.found = found.size();
  std::map<std::uint32_t, int> owner;  // point -> true object
  for (std::size_t t = 0; t < truth.size(); ++t) {
    for (std::uint32_t i : truth[t]) owner[i] = static_cast<int>(t);
  }
  // overlap[t][f]: points of true object t in segment f.
  std::vector<std::vector<std::size_t>> overlap(truth.size(),
                                                std::vector<std::size_t>(found.size()));
  for (std::size_t f = 0; f < found.size(); ++f) {
    for (std::uint32_t i : found[f]) {
      auto it = owner.find(i);
      if (it != owner.end()) ++overlap[static_cast<std::size_t>(it->second)][f];
    }
  }
  s.match.assign(truth.size(), -1);
  std::vector<bool> used(found.size(), false);
  for (std::size_t t = 0; t < truth.size(); ++t) {
    double best = 0;
    int best_f = -1;
    for (std::size_t f = 0; f < found.size(); ++f) {
      const double inter = static_cast<double>(overlap[t][f]);
      const double uni = static_cast<double>(truth[t].size() + found[f].size()) - inter;
      const double iou = uni > 0 ? inter / uni : 0;
      if (iou > best) {
        best = iou;
        best_f = static_cast<int>(f);
      }
    }
    // IoU above 0.5 is one to one by itself; `used` keeps lower thresholds so.
    if (best >= iou_threshold && best_f >= 0 && !used[static_cast<std::size_t>(best_f)]) {
      used[static_cast<std::size_t>(best_f)] = true;
      s.match[t] = best_f;
      ++s.matched;
    }
    std::size_t pieces = 0;  // segments that lie mostly (> half their points) in this object
    for (std::size_t f = 0; f < found.size(); ++f) {
      if (2 * overlap[t][f] > found[f].size() && overlap[t][f] * 10 >= truth[t].size()) ++pieces;
    }
    if (pieces >= 2) ++s.over;
  }
  for (std::size_t f = 0; f < found.size(); ++f) {
    std::size_t objects = 0;  // true objects that have more than half their points here
    for (std::size_t t = 0; t < truth.size(); ++t) {
      if (2 * overlap[t][f] > truth[t].size()) ++objects;
    }
    if (objects >= 2) ++s.under;
  }
  return s;
}

}  // namespace orthonet
