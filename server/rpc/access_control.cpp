#include "rpc/access_control.h"

#include <fstream>
#include <sstream>

namespace orthonet {
namespace {

// Compares without stopping at the first difference, so timing does not reveal a prefix.
bool SameSecret(const std::string& a, std::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

}  // namespace

StatusOr<AccessControl> AccessControl::FromTokensFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return InvalidArgument("cannot read tokens_file " + path);
  AccessControl ac;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream is(line);
    std::string role, secret, extra;
    if (!(is >> role)) continue;  // blank or comment
    const std::string where = path + ":" + std::to_string(n) + ": ";
    if (!(is >> secret) || (is >> extra)) {
      return InvalidArgument(where + "expected 'ROLE TOKEN' (role recognize or manage)");
    }
    if (role != "recognize" && role != "manage") {
      return InvalidArgument(where + "unknown role '" + role + "' (use recognize or manage)");
    }
    if (secret.size() < 16) {
      return InvalidArgument(where +
                             "token shorter than 16 characters; use a random one, e.g. "
                             "`openssl rand -hex 24`");
    }
    ac.tokens_.push_back({secret, role == "manage" ? Role::kManage : Role::kRecognize});
  }
  if (ac.tokens_.empty()) {
    return InvalidArgument("tokens_file " + path +
                           " holds no token; remove the setting to run "
                           "without authorization");
  }
  return ac;
}

grpc::Status AccessControl::Check(const grpc::ServerContext* ctx, Role needed,
                                  const char* method) const {
  if (tokens_.empty()) return grpc::Status::OK;
  const auto& md = ctx->client_metadata();
  auto it = md.find("authorization");
  constexpr std::string_view kBearer = "Bearer ";
  if (it == md.end() || it->second.size() <= kBearer.size() ||
      std::string_view(it->second.data(), kBearer.size()) != kBearer) {
    return {grpc::StatusCode::UNAUTHENTICATED,
            "this daemon requires a token: send metadata 'authorization: Bearer TOKEN'"};
  }
  const std::string_view secret(it->second.data() + kBearer.size(),
                                it->second.size() - kBearer.size());
  for (const Token& t : tokens_) {
    if (!SameSecret(t.secret, secret)) continue;
    if (t.role == Role::kManage || needed == Role::kRecognize) return grpc::Status::OK;
    return {grpc::StatusCode::PERMISSION_DENIED,
            std::string(method) + " needs a token of role 'manage'; this one may only recognize"};
  }
  return {grpc::StatusCode::UNAUTHENTICATED, "unknown token"};
}

}  // namespace orthonet
