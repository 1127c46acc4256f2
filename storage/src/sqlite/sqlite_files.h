// What an SQLite memory needs of the file system around it (its -wal and -shm beside the file),
// and the messages that tell an operator what to change when it does not have it. Private to
// storage/.
#pragma once

#include <cstdint>
#include <string>

namespace orthonet::sqlite {

// Whether this process (its effective uid) may create files beside `path`, as SQLite must.
bool FolderWritable(const std::string& path);
// What to do about a memory this process may read but not write.
std::string NotWritable(const std::string& path, const std::string& why);
// An SQLite URI for a file name (RFC 3986: '%', '?' and '#' escaped) with query parameters.
std::string FileUri(const std::string& path, const std::string& query);
// Bytes of the file, 0 when it does not exist.
std::uint64_t FileSize(const std::string& path);

}  // namespace orthonet::sqlite
