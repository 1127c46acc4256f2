#include "daemon/tls_credentials.h"

#include <fstream>
#include <sstream>
#include <string>

#include "app/log.h"

namespace orthonet {
namespace {

StatusOr<std::string> ReadPem(const std::string& key, const std::string& path) {
  std::ifstream in(path);
  if (!in) return InvalidArgument(key + ": cannot read " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  if (ss.str().find("-----BEGIN") == std::string::npos) {
    return InvalidArgument(key + ": " + path + " is not a PEM file");
  }
  return ss.str();
}

}  // namespace

StatusOr<std::shared_ptr<grpc::ServerCredentials>> ServerCredentials(const ServerConfig& c) {
  // Validate (config.cpp) saw to it that the files come in the pairs TLS needs.
  if (c.tls_cert.empty()) return grpc::InsecureServerCredentials();
  StatusOr<std::string> cert = ReadPem("tls_cert", c.tls_cert);
  if (!cert.ok()) return cert.status();
  StatusOr<std::string> key = ReadPem("tls_key", c.tls_key);
  if (!key.ok()) return key.status();
  grpc::SslServerCredentialsOptions options(
      c.tls_client_ca.empty() ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
                              : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  options.pem_key_cert_pairs.push_back({*key, *cert});
  if (!c.tls_client_ca.empty()) {
    StatusOr<std::string> ca = ReadPem("tls_client_ca", c.tls_client_ca);
    if (!ca.ok()) return ca.status();
    options.pem_root_certs = *ca;
  }
  log::Info(std::string("TLS on") +
            (c.tls_client_ca.empty() ? "" : ", client certificates required"));
  return grpc::SslServerCredentials(options);
}

}  // namespace orthonet
