// The console's page (client/console/page/), compiled into the binary by embed_page.cmake.
#pragma once

#include <string_view>
#include <vector>

namespace orthonet::console {

struct PageFile {
  std::string_view path;  // "/index.html", "/console.js", ...
  std::string_view content_type;
  std::string_view body;
};

const std::vector<PageFile>& PageFiles();

}  // namespace orthonet::console
