// GOOD: Global Orthographic Object Descriptor (Kasaei et al., Pattern Recognition Letters 2016).
// Weight-free: three n x n histograms of the points projected on the planes of GOOD's own PCA
// frame, each normalised to sum 1, concatenated in an order set by entropy and variance. This
// follows the author's implementation (PCL pull request #1907), which the golden test in tests/core
// reproduces.
#pragma once

#include "orthonet/core/status.h"

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "orthonet/core/encoders/encoder.h"
#include "orthonet/core/encoders/encoder_defaults.h"

namespace orthonet {

enum class GoodSignRule {
  // As in PR #1907: one product s = s_x * s_y from point counts with a 10% margin, applied to the
  // histogram axes. Reproduces the author's numbers, but the result still depends on the signs the
  // eigen-solver returns, so it is not invariant to rotating the object.
  kAuthor,
  // orthonet's default: the sign of X and of Y are each set so that most points lie on their
  // positive side (ties: third moment), then Z = X x Y. Independent of the solver's signs.
  kPerAxis,
};

struct GoodOptions {
  int bins = 5;                    // n: histogram bins per side
  float sign_threshold = 0.0015f;  // points within +-t of a plane are not counted (cloud units)
  float margin = 0.02f;            // added to the largest box edge for the grid side (cloud units)
  GoodSignRule sign_rule = GoodSignRule::kPerAxis;

  // OK when every field is in its range; else INVALID_ARGUMENT naming the setting (as orthonetd
  // calls it) and what it accepts.
  Status Validate() const;
};

struct GoodResult {
  std::vector<float> descriptor;          // 3 * bins * bins
  Eigen::Matrix4f transform;              // cloud frame -> GOOD frame, [R | -R c]
  Eigen::Vector3f bbox_center;            // cloud frame
  Eigen::Vector3f bbox_dimensions;        // along GOOD's X, Y, Z
  std::array<std::string, 3> view_order;  // e.g. {"XoY", "YoZ", "XoZ"}
};

// Computes GOOD on a cloud with finite points (at least one).
GoodResult ComputeGood(const PointCloud& cloud, const GoodOptions& options);

class GoodEncoder final : public Encoder {
 public:
  explicit GoodEncoder(GoodOptions options);
  std::string name() const override { return "good"; }
  std::string fingerprint() const override;
  std::size_t dimension() const override;
  float default_unknown_distance() const override { return kGoodUnknownDistance; }
  NeighbourRule default_neighbour_rule() const override { return kGoodDefaults.rule; }
  StoredFrames default_stored_frames() const override { return kGoodDefaults.stored_frames; }
  StatusOr<Descriptor> Encode(const PreparedObject& object) const override;

 private:
  GoodOptions options_;
};

}  // namespace orthonet
