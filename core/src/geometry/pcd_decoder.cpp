// The only translation unit of core that includes PCL's I/O headers (they are slow to compile).
#include "orthonet/core/geometry/pcd_decoder.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cstring>
#include <sstream>
#include <vector>

#include "file_bytes.h"
#include "orthonet/core/status_macros.h"

namespace orthonet {
namespace {

// More points than this in a header is refused before PCL allocates anything for it.
constexpr std::uint64_t kMaxHeaderPoints = 50'000'000;
// Nor may the declared body (points x bytes per point) exceed this plus 8 x the bytes received
// (ASCII and compressed bodies expand; a body cannot be much larger than what was sent).
constexpr std::uint64_t kBodyAllowance = 64ull << 20;

// PCL sizes its buffers from the header alone, so check the declared size first. The header is its
// lines up to the first whose key is DATA, in the first 4,096 bytes; returns where that line ends,
// which is all PCL's reader gets: no line after it that this check has not seen.
StatusOr<std::size_t> CheckHeader(std::string_view bytes) {
  const std::size_t end = std::min<std::size_t>(bytes.size(), 4096);
  std::istringstream header{std::string(bytes.substr(0, end))};
  std::string line;
  std::uint64_t width = 1, height = 1, points = 0;
  std::vector<std::uint64_t> sizes, counts;
  std::size_t header_end = 0;
  for (std::streamoff start = 0; std::getline(header, line); start = header.tellg()) {
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    // The largest of every such line: PCL's reader takes a line for its key by the key's first
    // letters (POINTSX is POINTS) and sizes a buffer at each POINTS line.
    auto read = [&](std::uint64_t& v) {
      long double value = -1;
      ls >> value;
      if (!ls || value < 0 || value > 1e12) return false;
      v = std::max(v, static_cast<std::uint64_t>(value));
      return true;
    };
    auto is = [&](const char* name) { return key.rfind(name, 0) == 0; };
    if (is("WIDTH") && !read(width)) return InvalidArgument("PCD header has a bad WIDTH line");
    if (is("HEIGHT") && !read(height)) return InvalidArgument("PCD header has a bad HEIGHT line");
    if (is("POINTS") && !read(points)) return InvalidArgument("PCD header has a bad POINTS line");
    if (is("SIZE") || is("COUNT")) {
      // Each value must be a small whole number: PCL multiplies them into its buffer size.
      std::vector<std::uint64_t>& out = is("SIZE") ? sizes : counts;
      std::string token;
      while (ls >> token) {
        const bool digits =
            token.size() <= 6 && token.find_first_not_of("0123456789") == std::string::npos;
        const std::uint64_t v = digits ? std::stoull(token) : 0;
        const bool ok =
            is("SIZE") ? (v == 1 || v == 2 || v == 4 || v == 8) : (v >= 1 && v <= 100000);
        if (!ok) {
          return InvalidArgument("PCD header has a bad " + key.substr(0, 20) + " value '" +
                                 token.substr(0, 20) +
                                 "' (SIZE: 1, 2, 4 or 8; COUNT: 1 to 100000)");
        }
        out.push_back(v);
      }
    }
    if (is("DATA")) {
      const std::size_t newline = bytes.find('\n', static_cast<std::size_t>(start));
      header_end = newline == std::string_view::npos ? bytes.size() : newline + 1;
      break;
    }
  }
  if (header_end == 0) return InvalidArgument("PCD header has no DATA line (is this a PCD file?)");
  if (width > kMaxHeaderPoints || height > kMaxHeaderPoints || width * height > kMaxHeaderPoints ||
      points > kMaxHeaderPoints) {
    return InvalidArgument("PCD header declares more than " + std::to_string(kMaxHeaderPoints) +
                           " points; refusing to allocate that much");
  }
  std::uint64_t point_step = 0;
  for (std::size_t i = 0; i < sizes.size(); ++i)
    point_step += sizes[i] * (i < counts.size() ? counts[i] : 1);
  const std::uint64_t body = std::max(points, width * height) * point_step;
  if (body > kBodyAllowance + 8 * static_cast<std::uint64_t>(bytes.size())) {
    return InvalidArgument("PCD header declares " + std::to_string(body) +
                           " bytes of point data for a " + std::to_string(bytes.size()) +
                           "-byte file; refusing to allocate that much");
  }
  return header_end;
}

std::uint32_t ReadU32(const char* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

StatusOr<PointCloud> DecodeChecked(std::string_view bytes);

// The first field that pcl::fromPCLPointCloud2 would read into a pcl::PointXYZRGB's colour (its
// FieldMatches for rgb: "rgba" as UINT32, or "rgb" as FLOAT32 or UINT32, one value each), or null.
const pcl::PCLPointField* ColourField(const pcl::PCLPointCloud2& blob) {
  for (const pcl::PCLPointField& f : blob.fields) {
    if (f.count != 1) continue;
    if (f.name == "rgba" && f.datatype == pcl::PCLPointField::UINT32) return &f;
    if (f.name == "rgb" &&
        (f.datatype == pcl::PCLPointField::FLOAT32 || f.datatype == pcl::PCLPointField::UINT32)) {
      return &f;
    }
  }
  return nullptr;
}

// The points (and colours) read from the blob's rows as pcl::fromPCLPointCloud2 into a
// pcl::PointXYZ(RGB) cloud and a copy from it would give them, without that cloud in between
// (a Kinect frame decodes in about two thirds of the time: docs/results/speed.md). False where
// x, y or z is not one float32 (pcl's conversion then decides).
bool ReadRows(const pcl::PCLPointCloud2& blob, bool has_rgb, PointCloud& cloud) {
  std::uint32_t offset[3];
  const char* const names[3] = {"x", "y", "z"};
  for (int axis = 0; axis < 3; ++axis) {
    const pcl::PCLPointField& f =
        blob.fields[static_cast<std::size_t>(pcl::getFieldIndex(blob, names[axis]))];
    if (f.count != 1) return false;
    offset[axis] = f.offset;
  }
  const pcl::PCLPointField* colour = has_rgb ? ColourField(blob) : nullptr;
  const std::size_t n = static_cast<std::size_t>(blob.width) * blob.height;
  cloud.points.resize(n);
  if (has_rgb) cloud.rgb.assign(n, {0, 0, 0});  // no colour field pcl can read: black, as pcl
  std::size_t i = 0;
  for (std::uint32_t row = 0; row < blob.height; ++row) {
    const std::uint8_t* point = blob.data.data() + std::size_t{row} * blob.row_step;
    for (std::uint32_t col = 0; col < blob.width; ++col, ++i, point += blob.point_step) {
      Eigen::Vector3f& p = cloud.points[i];
      for (int axis = 0; axis < 3; ++axis) std::memcpy(&p[axis], point + offset[axis], 4);
      if (colour) {
        // Packed as pcl::PointXYZRGB holds it, little-endian: blue, green, red, alpha.
        const std::uint8_t* c = point + colour->offset;
        cloud.rgb[i] = {c[2], c[1], c[0]};
      }
    }
  }
  return true;
}

}  // namespace

StatusOr<PointCloud> DecodePcd(std::string_view bytes) {
  // PCL's reader throws on some malformed headers (e.g. a number that does not parse, found by
  // tests/fuzz/pcd_fuzzer); a request must never take the daemon down.
  try {
    return DecodeChecked(bytes);
  } catch (const std::exception& e) {
    return InvalidArgument(std::string("PCD could not be parsed: ") + e.what());
  } catch (...) {
    return InvalidArgument("PCD could not be parsed");
  }
}

namespace {

StatusOr<PointCloud> DecodeChecked(std::string_view bytes) {
  if (bytes.empty()) return InvalidArgument("PCD data is empty");
  ORTHONET_ASSIGN_OR_RETURN(const std::size_t header_end, CheckHeader(bytes));

  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0, data_type = 0;
  unsigned int data_idx = 0;
  pcl::PCDReader reader;
  // The header's lines only, not a copy of the whole frame.
  std::istringstream stream{std::string(bytes.substr(0, header_end))};
  if (reader.readHeader(stream, blob, origin, orientation, version, data_type, data_idx) < 0) {
    return InvalidArgument(
        "PCD header could not be parsed (check FIELDS/SIZE/TYPE/COUNT/WIDTH/"
        "HEIGHT/POINTS/DATA lines)");
  }
  // The rows are packed (both body readers write them so); PCL's reader sets row_step at the WIDTH
  // line, from the point size known by then, which a later SIZE or COUNT line can shrink.
  blob.row_step = blob.point_step * blob.width;
  if (pcl::getFieldIndex(blob, "x") < 0 || pcl::getFieldIndex(blob, "y") < 0 ||
      pcl::getFieldIndex(blob, "z") < 0) {
    return InvalidArgument("PCD has no x y z fields");
  }
  // The header's SIZE/TYPE/COUNT must describe a layout that fits in one point: PCL's conversion
  // trusts it and would read past the data otherwise (found by tests/fuzz/pcd_fuzzer: "SIZE 4 4
  // 0").
  for (const pcl::PCLPointField& f : blob.fields) {
    const std::size_t size = pcl::getFieldSize(f.datatype);
    if (size == 0 || f.count == 0 ||
        static_cast<std::size_t>(f.offset) + size * f.count > blob.point_step) {
      return InvalidArgument("PCD field '" + f.name +
                             "' has an invalid SIZE/TYPE/COUNT (each field needs a known type, a "
                             "size of 1, 2, 4 or 8 bytes and a count of at least 1)");
    }
  }
  for (const char* axis : {"x", "y", "z"}) {
    const pcl::PCLPointField& f =
        blob.fields[static_cast<std::size_t>(pcl::getFieldIndex(blob, axis))];
    if (f.datatype != pcl::PCLPointField::FLOAT32) {
      return InvalidArgument(std::string("PCD field ") + axis + " must be TYPE F SIZE 4 (float32)");
    }
  }
  const std::size_t body = static_cast<std::size_t>(blob.width) * blob.height * blob.point_step;
  int rc = 0;
  if (data_type == 0) {
    // readHeader may have read ahead; restart the body at the offset it reported.
    if (data_idx > bytes.size()) return InvalidArgument("PCD data is truncated after its header");
    std::istringstream body_stream{std::string(bytes.substr(data_idx))};
    rc = reader.readBodyASCII(body_stream, blob, version);
  } else {
    if (data_idx > bytes.size()) return InvalidArgument("PCD data is truncated after its header");
    const std::size_t available = bytes.size() - data_idx;
    if (data_type == 2) {
      if (available < 8) return InvalidArgument("PCD binary_compressed data is truncated");
      const std::uint32_t compressed = ReadU32(bytes.data() + data_idx);
      const std::uint32_t uncompressed = ReadU32(bytes.data() + data_idx + 4);
      if (compressed > available - 8) {
        return InvalidArgument(
            "PCD binary_compressed data is truncated: " + std::to_string(compressed) +
            " compressed bytes declared, " + std::to_string(available - 8) + " present");
      }
      if (uncompressed != body) {
        return InvalidArgument("PCD binary_compressed size does not match the header: " +
                               std::to_string(uncompressed) + " bytes vs " + std::to_string(body));
      }
    } else if (available < body) {
      return InvalidArgument("PCD binary data is truncated: header declares " +
                             std::to_string(body) + " bytes, " + std::to_string(available) +
                             " present");
    }
    rc = reader.readBodyBinary(reinterpret_cast<const unsigned char*>(bytes.data()), blob, version,
                               data_type == 2, data_idx);
  }
  if (rc < 0) return InvalidArgument("PCD body could not be read (malformed or truncated data)");
  if (blob.data.size() < body) return InvalidArgument("PCD body is shorter than its header says");

  PointCloud cloud;
  // No points: PCL's conversion would index an empty buffer; validation reports "no points".
  if (body == 0 || blob.width * blob.height == 0) return cloud;
  const bool has_rgb =
      pcl::getFieldIndex(blob, "rgb") >= 0 || pcl::getFieldIndex(blob, "rgba") >= 0;
  if (!ReadRows(blob, has_rgb, cloud)) {
    cloud = PointCloud{};
    if (has_rgb) {
      pcl::PointCloud<pcl::PointXYZRGB> pc;
      pcl::fromPCLPointCloud2(blob, pc);
      cloud.points.reserve(pc.size());
      cloud.rgb.reserve(pc.size());
      for (const auto& p : pc) {
        cloud.points.emplace_back(p.x, p.y, p.z);
        cloud.rgb.push_back({p.r, p.g, p.b});
      }
    } else {
      pcl::PointCloud<pcl::PointXYZ> pc;
      pcl::fromPCLPointCloud2(blob, pc);
      cloud.points.reserve(pc.size());
      for (const auto& p : pc) cloud.points.emplace_back(p.x, p.y, p.z);
    }
  }
  if (blob.height > 1) {  // organized: NaNs are kept in place (validation refuses them in objects)
    cloud.width = blob.width;
    cloud.height = blob.height;
  }
  return cloud;
}

}  // namespace

StatusOr<PointCloud> LoadPcdFile(const std::string& path) {
  const std::optional<std::string> bytes = ReadFileBytes(path);
  if (!bytes) return NotFound("cannot open PCD file " + path);
  StatusOr<PointCloud> cloud = DecodePcd(*bytes);
  if (!cloud.ok()) return Status(cloud.status().code(), path + ": " + cloud.status().message());
  return cloud;
}

}  // namespace orthonet
