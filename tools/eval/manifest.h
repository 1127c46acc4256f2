// Dataset manifests in the shared format: CSV with a header naming at least the columns
// path, category, split (paths relative to the manifest's folder).
#pragma once

#include <string>
#include <vector>

#include "orthonet/core/status.h"

namespace orthonet {

struct ManifestEntry {
  std::string path;  // absolute (manifest folder + relative path)
  std::string category;
  std::string split;
};

StatusOr<std::vector<ManifestEntry>> ReadManifest(const std::string& manifest_path);

// Entries of one split ("" = all), at most limit_per_class per category (0 = no limit), in file
// order.
std::vector<ManifestEntry> SelectEntries(const std::vector<ManifestEntry>& all,
                                         const std::string& split, std::size_t limit_per_class);

}  // namespace orthonet
