#include "status_reply.h"

#include <nlohmann/json.hpp>

#include "orthonet/v1/status_code_name.h"

namespace orthonet::console {

int HttpStatusOf(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::OUT_OF_RANGE:
      return 400;
    case grpc::StatusCode::UNAUTHENTICATED:
      return 401;
    case grpc::StatusCode::PERMISSION_DENIED:
      return 403;
    case grpc::StatusCode::NOT_FOUND:
      return 404;
    case grpc::StatusCode::ALREADY_EXISTS:
    case grpc::StatusCode::ABORTED:
    case grpc::StatusCode::FAILED_PRECONDITION:
      return 409;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return 429;
    case grpc::StatusCode::UNAVAILABLE:
      return 503;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return 504;
    default:
      return 502;
  }
}

void ReplyError(int http_status, const std::string& code, const std::string& message,
                httplib::Response& res) {
  res.status = http_status;
  res.set_content(nlohmann::json{{"error", message}, {"code", code}}.dump(), "application/json");
}

void ReplyDaemonError(const grpc::Status& status, const std::string& target,
                      httplib::Response& res) {
  std::string message = status.error_message();
  switch (status.error_code()) {
    case grpc::StatusCode::UNAVAILABLE:
      message = "cannot reach orthonetd at " + target + " (" + message +
                "): is it running? (systemctl status orthonetd)";
      break;
    case grpc::StatusCode::UNAUTHENTICATED:
    case grpc::StatusCode::PERMISSION_DENIED:
      message += " (enter a token of the right role in the page's Token field)";
      break;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      message = "orthonetd did not answer in time (" + message + "); try again";
      break;
    default:
      break;
  }
  ReplyError(HttpStatusOf(status.error_code()), v1::StatusCodeName(status.error_code()), message,
             res);
}

void ReplyJson(const std::string& json, httplib::Response& res) {
  res.status = 200;
  res.set_content(json, "application/json");
}

}  // namespace orthonet::console
