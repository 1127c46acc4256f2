// The server's credentials from its configuration: plaintext unless tls_cert and tls_key are set;
// mutual TLS with tls_client_ca.
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>

#include "app/server_config.h"
#include "orthonet/core/status.h"

namespace orthonet {

// INVALID_ARGUMENT naming the key when a file cannot be read or is not PEM.
StatusOr<std::shared_ptr<grpc::ServerCredentials>> ServerCredentials(const ServerConfig& config);

}  // namespace orthonet
