#include "sqlite_files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>

namespace orthonet::sqlite {

bool FolderWritable(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  const std::string folder =
      slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  return ::faccessat(AT_FDCWD, folder.c_str(), W_OK, AT_EACCESS) == 0;
}

std::string NotWritable(const std::string& path, const std::string& why) {
  return path + " cannot be written by orthonetd (uid " + std::to_string(::geteuid()) +
         "): " + why +
         ". Teaching needs write access to the file and to its folder (SQLite keeps " + path +
         "-wal and " + path +
         "-shm beside it): give the service's user that access, or set read_only = true to serve "
         "recognition from this memory without teaching; the file was left untouched";
}

std::string FileUri(const std::string& path, const std::string& query) {
  std::string uri = "file:";
  for (char c : path) {
    if (c == '%' || c == '?' || c == '#') {
      char hex[4];
      std::snprintf(hex, sizeof hex, "%%%02X", static_cast<unsigned char>(c));
      uri += hex;
    } else {
      uri += c;
    }
  }
  return uri + "?" + query;
}

std::uint64_t FileSize(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? static_cast<std::uint64_t>(st.st_size) : 0;
}

}  // namespace orthonet::sqlite
