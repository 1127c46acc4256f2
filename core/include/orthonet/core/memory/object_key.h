// ObjectKey: the key InstanceMemory files a view's object under, from the object's name as the
// teacher gave it (storage keeps the name). The same name gives the same key in every process, so
// daemons sharing one memory calibrate alike.
#pragma once

#include <cstdint>
#include <string_view>

namespace orthonet {

// 0 (a view of its own) for an empty name; else a 64-bit FNV-1a hash of it, never 0.
constexpr std::uint64_t ObjectKey(std::string_view object) {
  if (object.empty()) return 0;
  std::uint64_t h = 14695981039346656037ull;
  for (char c : object) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h == 0 ? 1 : h;
}

}  // namespace orthonet
