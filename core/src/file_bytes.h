#pragma once

#include <optional>
#include <string>

namespace orthonet {

// The whole file, or nothing if it cannot be read. Read in large blocks into room reserved for
// the file's size where it has one: a model of 14 MB copied byte by byte through an
// istreambuf_iterator cost each CNN start about a second under AddressSanitizer.
std::optional<std::string> ReadFileBytes(const std::string& path);

}  // namespace orthonet
