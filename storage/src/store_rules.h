// The memory's rules that do not depend on the database: what a request id that was seen before
// answers, which renames are refused, and the messages of what is not there. Both backends apply
// them; only their SQL differs.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "orthonet/core/status.h"
#include "orthonet/storage/memory_store.h"

namespace orthonet {

// A row of the requests table: the answer a request id got when it was first applied.
struct RequestAnswer {
  std::string category;
  bool created = false;
  std::string view_ids;  // JoinIds form
  std::uint64_t category_views = 0;
  std::uint64_t version = 0;
};

// The first answer again (replayed), or INVALID_ARGUMENT when the id was used for another
// category: a retry must be the same request.
StatusOr<InsertResult> ReplayRequest(const RequestAnswer& prior, std::string_view request_id,
                                     std::string_view category);

// INVALID_ARGUMENT when a category would be renamed to its own name.
Status CheckRename(std::string_view from, std::string_view to);

// NOT_FOUND for a category that is not there: `consequence` says what was not done ("nothing
// was removed"); without one, where the learned categories are listed.
Status NoSuchCategory(std::string_view name, std::string_view consequence = {});
Status NoSuchView(std::uint64_t view_id);
// A change log entry of a kind this build does not know (a newer orthonetd wrote it).
Status UnknownChangeKind(std::int64_t seq, std::string_view memory, std::string_view kind);

}  // namespace orthonet
