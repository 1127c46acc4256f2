// Fuzzes what a PointCloud.pcd field reaches in orthonetd: PCD decoding (header parsing, size
// checks, PCL's reader), validation, the reference frame and the GOOD descriptor. Any input must
// give either a descriptor or an error Status: no crash, no sanitizer report, no hang.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "orthonet/core/encoders/good_descriptor.h"
#include "orthonet/core/geometry/pcd_decoder.h"
#include "orthonet/core/geometry/prepared_object.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace orthonet;
  static const GoodEncoder good(GoodOptions{});
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  StatusOr<PointCloud> cloud = DecodePcd(bytes);
  if (!cloud.ok()) return 0;
  ValidationLimits limits;
  limits.max_points = 200000;  // as a daemon would bound it; keeps each run fast
  StatusOr<PreparedObject> object = PrepareObject(std::move(cloud).value(), limits);
  if (!object.ok()) return 0;
  StatusOr<Descriptor> d = good.Encode(*object);
  if (d.ok() && d->size() != good.dimension()) __builtin_trap();
  return 0;
}
