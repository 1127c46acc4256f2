#include "file_bytes.h"

#include <array>
#include <fstream>

namespace orthonet {

std::optional<std::string> ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::string bytes;
  // A pipe has no size (the seek fails): it is read all the same, without the reservation.
  if (in.seekg(0, std::ios::end)) {
    const std::streamoff size = in.tellg();
    if (size > 0) bytes.reserve(static_cast<std::size_t>(size));
  }
  in.clear();
  in.seekg(0);
  in.clear();
  std::array<char, 1 << 16> block;
  while (in.read(block.data(), block.size()) || in.gcount() > 0) {
    bytes.append(block.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) return std::nullopt;
  return bytes;
}

}  // namespace orthonet
