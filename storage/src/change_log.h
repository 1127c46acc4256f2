// What both backends store of the change log and of request ids the same way: a change's kind
// as text, and a list of view ids as "1,2,3".
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "orthonet/storage/memory_store.h"

namespace orthonet::storage {

std::optional<ChangeKind> ParseChangeKind(std::string_view name);
std::string JoinIds(const std::vector<std::uint64_t>& ids);
std::vector<std::uint64_t> SplitIds(const std::string& s);

}  // namespace orthonet::storage
