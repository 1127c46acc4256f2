#include "orthonet/core/memory/open_set_keys.h"

namespace orthonet {

const std::vector<OpenSetKey>& OpenSetKeys() {
  using O = settings::KeysOf<OpenSetOptions>;
  static const std::vector<OpenSetKey> keys = {
      O::Number<double>(
          "unknown_quantile",
          "with unknown_calibration: objects like the taught ones answered unknown are about "
          "1 - this; a category turns objects away only from n objects, n + 1 >= 1 / (1 - this) "
          "(19 at 0.95; a view not taught as part of a named object or track is one)",
          [](OpenSetOptions& o) -> double& { return o.quantile; }, 0.5, 1.0),
      O::Number<double>(
          "unknown_margin",
          "with unknown_calibration: an answer is unknown when its novelty exceeds this many "
          "times that quantile of the stored views' own novelties",
          [](OpenSetOptions& o) -> double& { return o.margin; }, 0.1, 100.0),
      O::Number<std::size_t>(
          "unknown_neighbours",
          "with unknown_calibration: novelty is the distance to the mean of this many nearest "
          "views of the answered category",
          [](OpenSetOptions& o) -> std::size_t& { return o.neighbours; }, std::size_t{1},
          std::size_t{64}),
  };
  return keys;
}

}  // namespace orthonet
