// What the page is told when something fails: an HTTP status and {"error", "code"} in JSON, with
// a message a person at the page can act on (the daemon's own message, and what to do about
// the usual causes).
#pragma once

#include <grpcpp/support/status.h>
#include "httplib_include.h"

#include <string>

namespace orthonet::console {

// The HTTP status for a daemon's gRPC status (INVALID_ARGUMENT 400, NOT_FOUND 404, ...).
int HttpStatusOf(grpc::StatusCode code);

// Writes the error reply for a failed daemon call to `target`.
void ReplyDaemonError(const grpc::Status& status, const std::string& target,
                      httplib::Response& res);

// Writes an error of the console's own (a bad upload, a missing field): `code` as the page shows
// it, e.g. "INVALID_ARGUMENT".
void ReplyError(int http_status, const std::string& code, const std::string& message,
                httplib::Response& res);

// Writes a JSON body with status 200.
void ReplyJson(const std::string& json, httplib::Response& res);

}  // namespace orthonet::console
