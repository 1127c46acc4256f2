#include "orthonet/core/memory/category_label.h"

#include <string>

namespace orthonet {

Status ValidateCategoryLabel(std::string_view label) {
  if (label.empty()) return InvalidArgument("category is empty; give a label such as \"mug\"");
  if (label.size() > kMaxLabelLength) {
    return InvalidArgument("category has " + std::to_string(label.size()) +
                           " characters; at most " + std::to_string(kMaxLabelLength) +
                           " are allowed");
  }
  for (std::size_t i = 0; i < label.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(label[i]);
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.' || c == ':' || c == '/' || c == ' ';
    if (!ok) {
      return InvalidArgument("category has a character that is not allowed at position " +
                             std::to_string(i) + " (byte 0x" +
                             std::string(1, "0123456789abcdef"[c >> 4]) +
                             std::string(1, "0123456789abcdef"[c & 15]) +
                             "); use letters, digits, space and _ - . : /");
    }
  }
  if (label.front() == ' ' || label.back() == ' ') {
    return InvalidArgument("category starts or ends with a space");
  }
  if (label == kUnknownLabel) {
    return InvalidArgument("\"unknown\" is reserved for objects the memory does not recognize");
  }
  return Status::Ok();
}

}  // namespace orthonet
