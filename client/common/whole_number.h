// How the client's programs (the orthonet CLI, orthonet-console) read a number flag.
#pragma once

#include <optional>
#include <sstream>
#include <string>

namespace orthonet {

// The whole of `text` as a number of type T, >= 0 ("12abc", "-1" and "" are refused, not read as
// 12, a huge count or 0); nullopt otherwise.
template <typename T>
std::optional<T> WholeNumber(const std::string& text) {
  std::istringstream in(text);
  T value{};
  if (text.empty() || text[0] == '-' || !(in >> value) || !in.eof() || value < T{}) {
    return std::nullopt;
  }
  return value;
}

}  // namespace orthonet
