#include "store_rules.h"

#include "change_log.h"

namespace orthonet {

StatusOr<InsertResult> ReplayRequest(const RequestAnswer& prior, std::string_view request_id,
                                     std::string_view category) {
  if (prior.category != category) {
    return InvalidArgument("request_id '" + std::string(request_id) +
                           "' was already used for category '" + prior.category +
                           "'; use a new request_id for a new request");
  }
  InsertResult out;
  out.category = prior.category;
  out.created = prior.created;
  out.view_ids = storage::SplitIds(prior.view_ids);
  out.category_views = prior.category_views;
  out.version = prior.version;
  out.replayed = true;
  return out;
}

Status CheckRename(std::string_view from, std::string_view to) {
  if (from == to) return InvalidArgument("'" + std::string(from) + "' is already its name");
  return Status::Ok();
}

Status NoSuchCategory(std::string_view name, std::string_view consequence) {
  if (consequence.empty()) {
    return NotFound("no category '" + std::string(name) +
                    "' (ListCategories shows the learned ones; labels are case sensitive)");
  }
  return NotFound("no category '" + std::string(name) + "'; " + std::string(consequence));
}

Status NoSuchView(std::uint64_t view_id) {
  return NotFound("no stored view " + std::to_string(view_id) +
                  "; GetCategory lists a category's view ids");
}

Status UnknownChangeKind(std::int64_t seq, std::string_view memory, std::string_view kind) {
  return FailedPrecondition("change " + std::to_string(seq) + " of " + std::string(memory) +
                            " has the unknown kind '" + std::string(kind) +
                            "' (written by a newer orthonetd?)");
}

}  // namespace orthonet
