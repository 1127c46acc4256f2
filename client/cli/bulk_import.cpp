#include "bulk_import.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "orthonet/v1/status_code_name.h"

namespace orthonet::cli {
namespace fs = std::filesystem;

std::vector<std::string> ExpandPcdPaths(const std::vector<std::string>& paths) {
  std::vector<std::string> out;
  for (const std::string& p : paths) {
    std::error_code ec;
    if (!fs::is_directory(p, ec)) {
      out.push_back(p);
      continue;
    }
    std::vector<std::string> found;
    for (const auto& e : fs::directory_iterator(p, ec)) {
      if (e.is_regular_file() && e.path().extension() == ".pcd") found.push_back(e.path().string());
    }
    std::sort(found.begin(), found.end());
    out.insert(out.end(), found.begin(), found.end());
  }
  return out;
}

namespace {

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    while (!cell.empty() && (cell.back() == '\r' || cell.back() == ' ')) cell.pop_back();
    cells.push_back(cell);
  }
  // getline drops an empty last cell ("a,b,"): an empty object column is still a column.
  const std::size_t end = line.find_last_not_of("\r ");
  if (end != std::string::npos && line[end] == ',') cells.emplace_back();
  return cells;
}

void Progress(std::size_t done, std::size_t total, std::size_t categories, double seconds) {
  constexpr int kWidth = 30;
  const int filled = total ? static_cast<int>(kWidth * done / total) : kWidth;
  std::cerr << "\rimport [" << std::string(filled, '#') << std::string(kWidth - filled, '-') << "] "
            << done << "/" << total << " views, " << categories << " categories, "
            << static_cast<int>(seconds > 0 ? done / seconds : 0) << " views/s   " << std::flush;
}

}  // namespace

int ImportManifest(Client& client, const std::string& manifest, const ImportOptions& options) {
  std::ifstream in(manifest);
  if (!in) {
    std::cerr << "orthonet: cannot read " << manifest << "\n";
    return 2;
  }
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = SplitCsv(line);
  auto column = [&](const char* name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const std::size_t c_path = column("path"), c_cat = column("category"), c_split = column("split"),
                    c_object = column("object");
  if (c_path >= header.size() || c_cat >= header.size()) {
    std::cerr << "orthonet: " << manifest << " needs a header with the columns path, category\n";
    return 2;
  }
  const fs::path base = fs::path(manifest).parent_path();
  // In file order per category: each file with its object (the object column, '' without it).
  struct Row {
    std::string path, object;
  };
  std::map<std::string, std::vector<Row>> by_category;
  std::size_t total = 0;
  for (int n = 2; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    const std::vector<std::string> cells = SplitCsv(line);
    if (cells.size() < header.size()) {
      std::cerr << "orthonet: " << manifest << ":" << n << ": expected " << header.size()
                << " columns\n";
      return 2;
    }
    if (!options.split.empty() && (c_split >= cells.size() || cells[c_split] != options.split))
      continue;
    auto& list = by_category[cells[c_cat]];
    if (options.limit_per_class && list.size() >= options.limit_per_class) continue;
    list.push_back(
        {(base / cells[c_path]).string(), c_object < cells.size() ? cells[c_object] : ""});
    ++total;
  }
  const auto start = std::chrono::steady_clock::now();
  // done: files sent; stored: views the daemon holds for them (more with camera views).
  std::size_t done = 0, stored = 0, categories = 0, batch_number = 0;
  for (const auto& [category, files] : by_category) {
    ++categories;
    // A batch holds files of one object only (consecutive rows of it).
    for (std::size_t i = 0, end = 0; i < files.size(); i = end) {
      std::vector<v1::PointCloud> views;
      end = i;
      while (end < std::min(files.size(), i + std::max<std::size_t>(1, options.batch)) &&
             files[end].object == files[i].object) {
        ++end;
      }
      for (std::size_t j = i; j < end; ++j) {
        v1::PointCloud cloud;
        std::string error;
        if (!CloudFromPcdFile(files[j].path, &cloud, &error)) {
          std::cerr << "\northonet: " << error << "\n";
          return 2;
        }
        views.push_back(std::move(cloud));
      }
      const std::string request_id =
          options.request_prefix.empty()
              ? ""
              : options.request_prefix + "-" + std::to_string(batch_number);
      ++batch_number;
      auto r =
          client.TeachObject(category, files[i].object, views, request_id, options.camera_views);
      if (!r.ok()) {
        std::cerr << "\northonet: teaching " << category << " from " << files[i].path << ": "
                  << v1::StatusCodeName(r.status.error_code()) << ": " << r.status.error_message()
                  << "\n(" << done << " views were stored before this error)\n";
        return 1;
      }
      done += views.size();
      stored += r.response.stored_views();
      Progress(done, total, categories,
               std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cerr << "\n";
  std::cout << "imported " << done << " views into " << by_category.size() << " categories in " << s
            << " s";
  if (stored != done) std::cout << " (" << stored << " views stored)";
  std::cout << "\n";
  return 0;
}

}  // namespace orthonet::cli
