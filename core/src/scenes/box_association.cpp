#include "orthonet/core/scenes/box_association.h"

#include <dlib/optimization/max_cost_assignment.h>

#include <algorithm>
#include <cmath>

namespace orthonet {

std::vector<std::optional<std::size_t>> AssociateBoxes(std::span<const WorldBox> followed,
                                                       std::span<const WorldBox> frame,
                                                       float gate) {
  std::vector<std::optional<std::size_t>> out(frame.size());
  if (followed.empty() || frame.empty()) return out;
  // max_cost_assignment maximises integer costs over a square matrix: a pair within the gate
  // costs (its gate - its distance) in micrometres-of-gate units, every other pair 0 (and padded
  // rows and columns 0), so that any admissible pair beats none and nearer pairs beat farther.
  const std::size_t n = std::max(followed.size(), frame.size());
  dlib::matrix<long> cost(static_cast<long>(n), static_cast<long>(n));
  cost = 0;
  auto limit = [&](std::size_t f, std::size_t t) {
    return gate * std::max(frame[f].diagonal, followed[t].diagonal);
  };
  for (std::size_t f = 0; f < frame.size(); ++f) {
    for (std::size_t t = 0; t < followed.size(); ++t) {
      const float d = (frame[f].centre - followed[t].centre).norm();
      const float g = limit(f, t);
      if (std::isfinite(d) && d < g && g > 0) {
        // Scaled so that a pair just inside the gate still costs at least 1.
        cost(static_cast<long>(f), static_cast<long>(t)) =
            1 + std::lround(1e6 * static_cast<double>((g - d) / g));
      }
    }
  }
  const std::vector<long> assignment = dlib::max_cost_assignment(cost);
  for (std::size_t f = 0; f < frame.size(); ++f) {
    const auto t = static_cast<std::size_t>(assignment[f]);
    if (t < followed.size() && cost(static_cast<long>(f), static_cast<long>(t)) > 0) out[f] = t;
  }
  return out;
}

}  // namespace orthonet
