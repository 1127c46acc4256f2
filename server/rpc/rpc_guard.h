// GuardRpc: runs one RPC's body so that whatever it returns, or throws, is logged and counted in
// GetStats alike. An exception escaping a handler would end the daemon for every client: it
// becomes INTERNAL (nothing applied beyond what was committed), logged with its message and
// counted as any other failure.
#pragma once

#include <chrono>
#include <exception>
#include <string>
#include <utility>

#include <grpcpp/grpcpp.h>

#include "app/log.h"
#include "orthonet/v1/status_code_name.h"
#include "rpc/rpc_stats.h"

namespace orthonet {

// `body(detail)` returns the RPC's status and may set `detail`, logged beside an OK answer.
template <typename Body>
grpc::Status GuardRpc(const char* method, const std::string& peer, RpcStats& stats, Body&& body) {
  const auto start = std::chrono::steady_clock::now();
  std::string detail;
  grpc::Status status;
  try {
    status = body(detail);
  } catch (const std::exception& e) {
    log::Error(std::string(method) + ": unexpected exception: " + e.what());
    status = grpc::Status(grpc::StatusCode::INTERNAL, std::string("internal error: ") + e.what());
  } catch (...) {
    log::Error(std::string(method) + ": unexpected exception");
    status = grpc::Status(grpc::StatusCode::INTERNAL, "internal error");
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  const char* code = v1::StatusCodeName(status.error_code());
  log::Rpc(method, peer, code, ms, status.ok() ? detail : status.error_message());
  stats.Record(method, code, ms);
  return status;
}

}  // namespace orthonet
