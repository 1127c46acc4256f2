// Bulk teaching for the orthonet CLI: a folder's PCD files, or a whole dataset manifest (CSV with
// the columns path, category, split, paths relative to the manifest) with a progress bar.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "orthonet/client/client.h"

namespace orthonet::cli {

// Paths as given, except that a folder stands for the .pcd files in it (sorted by name).
std::vector<std::string> ExpandPcdPaths(const std::vector<std::string>& paths);

struct ImportOptions {
  std::string split;                // only rows of this split; empty = all
  std::size_t batch = 8;            // views per Teach
  std::size_t limit_per_class = 0;  // 0 = all
  std::string request_prefix;       // if set, each Teach gets request_id PREFIX-N (safe to rerun)
  std::uint32_t camera_views = 0;   // TeachRequest.camera_views: complete models, also as N views
};

// Teaches every selected row; returns the CLI's exit status (0, 1 on a daemon error, 2 on a bad
// manifest). Progress on stderr, a summary on stdout.
int ImportManifest(Client& client, const std::string& manifest, const ImportOptions& options);

}  // namespace orthonet::cli
