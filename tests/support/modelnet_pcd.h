// ModelNet10's PCD files (../shared/datasets/modelnet10) read by core's decoder, for the
// in-process suites: as a cloud, or as the CloudSource that RecognitionPipeline takes.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <utility>

#include "orthonet/core/geometry/pcd_decoder.h"
#include "shared_data.h"

namespace orthonet::testing {

// The cloud of `relative` (e.g. "chair/train/chair_0001.pcd"); a failed read fails the test
// and gives an empty cloud.
inline PointCloud LoadModelNetPcd(const std::string& relative) {
  StatusOr<PointCloud> c = LoadPcdFile(ModelNetPath(relative));
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  return c.ok() ? std::move(c).value() : PointCloud{};
}

// A source decoding `relative` when called; it counts its calls in *decodes where given (a
// refused request must not decode at all).
inline std::function<StatusOr<PointCloud>()> ModelNetPcdSource(const std::string& relative,
                                                               int* decodes = nullptr) {
  const std::string path = ModelNetPath(relative);
  return [path, decodes] {
    if (decodes) ++*decodes;
    return LoadPcdFile(path);
  };
}

}  // namespace orthonet::testing
