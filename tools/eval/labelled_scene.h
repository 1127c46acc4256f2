// Labelled scenes of the mOSD dataset (../shared/datasets/mosd: organized Kinect frames whose
// points carry an object label) and the object-level scoring of a segmentation against them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "orthonet/core/geometry/cloud.h"
#include "orthonet/core/status.h"

namespace orthonet {

struct LabelledScene {
  PointCloud cloud;  // organized, NaNs in place
  // Per point: 0 invalid, 1-9 the table, 20-29 the first object, 30-39 the second, ...
  std::vector<std::uint32_t> labels;
  // mOSD's scene types, by file number: boxes 0-16, stacked boxes 17-24, occluded 25-32,
  // cylinders 33-44.
  std::string type;
};

StatusOr<LabelledScene> LoadMosdScene(const std::string& path, int number);
std::string MosdSceneType(int number);

// The ground-truth objects of a scene: labels >= 20 merged by label / 10 (an occluded object's
// parts are one object), each as its point indices.
std::vector<std::vector<std::uint32_t>> GroundTruthObjects(const LabelledScene& scene);

// Object-level scores at one IoU threshold.
struct SegmentationScore {
  std::size_t truth = 0, found = 0;  // objects in the ground truth, segments found
  std::size_t matched = 0;           // pairs with IoU >= threshold (one to one)
  std::size_t over = 0;   // true objects split: two or more segments each mostly inside them
  std::size_t under = 0;  // segments that hold most of the points of two or more true objects
  // For each true object, the index of the segment it matched, or -1.
  std::vector<int> match;
  void Add(const SegmentationScore& o);
};

SegmentationScore ScoreSegmentation(const std::vector<std::vector<std::uint32_t>>& truth,
                                    const std::vector<std::vector<std::uint32_t>>& found,
                                    double iou_threshold = 0.5);

}  // namespace orthonet
