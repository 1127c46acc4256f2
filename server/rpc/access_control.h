// AccessControl: optional bearer-token authorization with two roles, checked per RPC.
//   recognize: Recognize, ListCategories, GetCategory, GetViewImages, GetMemoryInfo (what a robot
//              needs to look);
//   manage:    everything, including Teach, Correct, Rename, Forget, DeleteView, Backup.
// Tokens come from a file of "ROLE TOKEN" lines ('#' comments); without a file everybody may do
// everything (the default, for a daemon that listens on loopback only). Health and reflection
// stay open: they reveal that the service runs and its API, not the memory.
#pragma once

#include <grpcpp/grpcpp.h>

#include <string>
#include <vector>

#include "orthonet/core/status.h"

namespace orthonet {

enum class Role { kRecognize, kManage };

class AccessControl {
 public:
  AccessControl() = default;  // open: every call allowed
  // Reads the tokens file. INVALID_ARGUMENT names the bad line.
  static StatusOr<AccessControl> FromTokensFile(const std::string& path);

  bool enabled() const { return !tokens_.empty(); }
  std::size_t tokens() const { return tokens_.size(); }
  // OK, UNAUTHENTICATED (no or unknown token) or PERMISSION_DENIED (role too weak).
  grpc::Status Check(const grpc::ServerContext* ctx, Role needed, const char* method) const;

 private:
  struct Token {
    std::string secret;
    Role role;
  };
  std::vector<Token> tokens_;
};

}  // namespace orthonet
