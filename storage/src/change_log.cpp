#include "change_log.h"

#include <sstream>

namespace orthonet {

const char* ChangeKindName(ChangeKind kind) {
  switch (kind) {
    case ChangeKind::kViews:
      return "views";
    case ChangeKind::kForgetCategory:
      return "forget";
    case ChangeKind::kDeleteView:
      return "delete_view";
    case ChangeKind::kRenameCategory:
      return "rename";
    case ChangeKind::kClassifier:
      return "classifier";
    case ChangeKind::kReencode:
      return "reencode";
  }
  return "?";
}

namespace storage {

std::optional<ChangeKind> ParseChangeKind(std::string_view name) {
  for (ChangeKind k :
       {ChangeKind::kViews, ChangeKind::kForgetCategory, ChangeKind::kDeleteView,
        ChangeKind::kRenameCategory, ChangeKind::kClassifier, ChangeKind::kReencode}) {
    if (name == ChangeKindName(k)) return k;
  }
  return std::nullopt;
}

std::string JoinIds(const std::vector<std::uint64_t>& ids) {
  std::ostringstream os;
  for (std::size_t i = 0; i < ids.size(); ++i) os << (i ? "," : "") << ids[i];
  return os.str();
}

std::vector<std::uint64_t> SplitIds(const std::string& s) {
  std::vector<std::uint64_t> ids;
  std::istringstream is(s);
  std::string part;
  while (std::getline(is, part, ',')) {
    if (!part.empty()) ids.push_back(std::stoull(part));
  }
  return ids;
}

}  // namespace storage
}  // namespace orthonet
