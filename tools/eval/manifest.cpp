#include "manifest.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace orthonet {
namespace {

std::vector<std::string> SplitCsvLine(const std::string& line) {
  // The shared manifests have no quoted fields; commas separate columns.
  std::vector<std::string> cols;
  std::stringstream ss(line);
  std::string col;
  while (std::getline(ss, col, ',')) {
    if (!col.empty() && col.back() == '\r') col.pop_back();
    cols.push_back(col);
  }
  return cols;
}

}  // namespace

StatusOr<std::vector<ManifestEntry>> ReadManifest(const std::string& manifest_path) {
  std::ifstream in(manifest_path);
  if (!in) return NotFound("cannot read manifest " + manifest_path);
  const std::filesystem::path root = std::filesystem::path(manifest_path).parent_path();
  std::string line;
  if (!std::getline(in, line)) return InvalidArgument(manifest_path + " is empty");
  const std::vector<std::string> header = SplitCsvLine(line);
  int ip = -1, ic = -1, is = -1;
  for (int i = 0; i < static_cast<int>(header.size()); ++i) {
    if (header[i] == "path") ip = i;
    if (header[i] == "category") ic = i;
    if (header[i] == "split") is = i;
  }
  if (ip < 0 || ic < 0 || is < 0) {
    return InvalidArgument(manifest_path + ": header must name the columns path, category, split");
  }
  std::vector<ManifestEntry> out;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    const std::vector<std::string> cols = SplitCsvLine(line);
    const int need = std::max({ip, ic, is});
    if (static_cast<int>(cols.size()) <= need) {
      return InvalidArgument(manifest_path + ":" + std::to_string(number) + ": too few columns");
    }
    out.push_back({(root / cols[ip]).string(), cols[ic], cols[is]});
  }
  return out;
}

std::vector<ManifestEntry> SelectEntries(const std::vector<ManifestEntry>& all,
                                         const std::string& split, std::size_t limit_per_class) {
  std::map<std::string, std::size_t> taken;
  std::vector<ManifestEntry> out;
  for (const ManifestEntry& e : all) {
    if (!split.empty() && e.split != split) continue;
    if (limit_per_class > 0 && taken[e.category] >= limit_per_class) continue;
    ++taken[e.category];
    out.push_back(e);
  }
  return out;
}

}  // namespace orthonet
