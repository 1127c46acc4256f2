#include "scenes/cluster_repair.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace orthonet {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

void MergeOccludedParts(const Cloud& cloud, const Eigen::Vector4f& plane, float max_gap,
                        float min_height, std::vector<pcl::PointIndices>& clusters) {
  constexpr std::size_t kMaxParts = 32, kMinPartPoints = 50, kSamples = 150;
  constexpr float kSameTop = 0.03f, kNearer = 0.02f, kShadowGap = 0.05f;
  const float kFloor = min_height / 2;
  std::sort(clusters.begin(), clusters.end(),
            [](const auto& a, const auto& b) { return a.indices.size() > b.indices.size(); });
  std::size_t parts = 0;
  while (parts < std::min(clusters.size(), kMaxParts) &&
         clusters[parts].indices.size() >= kMinPartPoints) {
    ++parts;
  }
  if (parts < 2) return;
  const int width = static_cast<int>(cloud.width), height = static_cast<int>(cloud.height);
  std::vector<int> owner(cloud.size(), -1);
  std::vector<float> top(parts, -std::numeric_limits<float>::max());
  std::vector<std::vector<int>> sample(parts);
  for (std::size_t k = 0; k < parts; ++k) {
    const pcl::Indices& idx = clusters[k].indices;
    for (int i : idx) {
      owner[static_cast<std::size_t>(i)] = static_cast<int>(k);
      const float h =
          plane.head<3>().dot(cloud[static_cast<std::size_t>(i)].getVector3fMap()) + plane[3];
      top[k] = std::max(top[k], h);
    }
    const std::size_t step = std::max<std::size_t>(1, idx.size() / kSamples);
    for (std::size_t j = 0; j < idx.size(); j += step) sample[k].push_back(idx[j]);
  }
  std::vector<std::size_t> root(parts);
  for (std::size_t k = 0; k < parts; ++k) root[k] = k;
  auto find = [&](std::size_t k) {
    while (root[k] != k) k = root[k] = root[root[k]];
    return k;
  };
  for (std::size_t a = 0; a < parts; ++a) {
    for (std::size_t b = a + 1; b < parts; ++b) {
      if (std::abs(top[a] - top[b]) > kSameTop) continue;
      float best = std::numeric_limits<float>::max();
      int pa = -1, pb = -1;
      for (int i : sample[a]) {
        for (int j : sample[b]) {
          const float d = (cloud[static_cast<std::size_t>(i)].getVector3fMap() -
                           cloud[static_cast<std::size_t>(j)].getVector3fMap())
                              .squaredNorm();
          if (d < best) best = d, pa = i, pb = j;
        }
      }
      if (std::sqrt(best) > max_gap) continue;
      const float near = std::min(cloud[static_cast<std::size_t>(pa)].getVector3fMap().norm(),
                                  cloud[static_cast<std::size_t>(pb)].getVector3fMap().norm());
      cv::LineIterator line(cv::Size(width, height), cv::Point(pa % width, pa / width),
                            cv::Point(pb % width, pb / width), 8);
      int between = 0, occluder = 0, shadow = 0;
      for (int n = 0; n < line.count; ++n, ++line) {
        const std::size_t i = static_cast<std::size_t>(line.pos().y) * cloud.width +
                              static_cast<std::size_t>(line.pos().x);
        const int who = owner[i];
        if (who == static_cast<int>(a) || who == static_cast<int>(b)) continue;
        ++between;
        const Eigen::Vector3f p = cloud[i].getVector3fMap();
        if (!p.allFinite()) {
          ++shadow;
        } else if (who >= 0 && p.norm() < near - kNearer) {
          ++occluder;
        } else if (who < 0 && plane.head<3>().dot(p) + plane[3] >= kFloor) {
          ++occluder;  // a hollow object's floor (a bowl's): above the table, below min_height
        }
      }
      // Without depth all the way: the shadow a rim casts across a hollow object's inside, when
      // the parts are that close.
      const bool in_shadow = std::sqrt(best) <= kShadowGap;
      if (between >= 2 && (2 * occluder >= between || in_shadow) &&
          10 * (occluder + shadow) >= 9 * between) {
        root[find(b)] = find(a);
      }
    }
  }
  std::vector<pcl::PointIndices> merged;
  std::vector<int> slot(parts, -1);
  for (std::size_t k = 0; k < clusters.size(); ++k) {
    if (k >= parts) {
      merged.push_back(std::move(clusters[k]));
      continue;
    }
    const std::size_t r = find(k);
    if (slot[r] < 0) {
      slot[r] = static_cast<int>(merged.size());
      merged.emplace_back();
    }
    pcl::Indices& into = merged[static_cast<std::size_t>(slot[r])].indices;
    into.insert(into.end(), clusters[k].indices.begin(), clusters[k].indices.end());
  }
  clusters = std::move(merged);
}

void SplitStacked(const Cloud& cloud, const Eigen::Vector4f& plane, std::size_t min_points,
                  std::vector<pcl::PointIndices>& clusters) {
  constexpr float kBin = 0.005f, kBelowTop = 0.03f;
  std::vector<pcl::PointIndices> out;
  for (pcl::PointIndices& c : clusters) {
    if (c.indices.size() < 2 * min_points) {
      out.push_back(std::move(c));
      continue;
    }
    std::vector<float> h(c.indices.size());
    float top = 0;
    for (std::size_t k = 0; k < h.size(); ++k) {
      h[k] = plane.head<3>().dot(cloud[static_cast<std::size_t>(c.indices[k])].getVector3fMap()) +
             plane[3];
      top = std::max(top, h[k]);
    }
    const auto bins = static_cast<std::size_t>(top / kBin) + 1;
    std::vector<std::size_t> count(bins, 0);
    for (float v : h)
      ++count[std::min(bins - 1, static_cast<std::size_t>(std::max(0.f, v) / kBin))];
    std::vector<std::size_t> sorted = count;
    std::sort(sorted.begin(), sorted.end());
    const std::size_t median = sorted[sorted.size() / 2];
    // The highest level surface at least kBelowTop under the top: a peak of the histogram.
    int cut = -1;
    const auto last = static_cast<int>((top - kBelowTop) / kBin);
    for (int b = last; b >= 1; --b) {
      const auto k = static_cast<std::size_t>(b);
      const bool peak = count[k] >= count[k - 1] && (k + 1 >= bins || count[k] >= count[k + 1]);
      if (peak && count[k] >= 8 * std::max<std::size_t>(median, 1) &&
          10 * count[k] >= c.indices.size()) {
        cut = b;
        break;
      }
    }
    if (cut < 0) {
      out.push_back(std::move(c));
      continue;
    }
    const float at = (static_cast<float>(cut) + 1.5f) * kBin;
    pcl::PointIndices upper, lower;
    for (std::size_t k = 0; k < h.size(); ++k) {
      (h[k] > at ? upper : lower).indices.push_back(c.indices[k]);
    }
    if (upper.indices.size() >= min_points && lower.indices.size() >= min_points) {
      out.push_back(std::move(upper));
      out.push_back(std::move(lower));
    } else {
      out.push_back(std::move(c));
    }
  }
  clusters = std::move(out);
}

}  // namespace orthonet
