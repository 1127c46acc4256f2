// orthonet-console's command line: where it listens, which daemon it talks to and how.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "orthonet/client/client.h"

namespace orthonet::console {

struct ConsoleFlags {
  // Loopback by default: the page can teach and forget, so it is not offered to the network
  // unless the operator says so.
  std::string listen_host = "127.0.0.1";
  int listen_port = 8470;
  std::string target = "127.0.0.1:50051";  // or $ORTHONET_TARGET, as the CLI
  // The channel's settings (deadline, client name, TLS). The token is never here: each request
  // of the page carries its operator's, and the console passes it on without keeping it.
  ClientOptions client;
  // Largest upload (a frame) the console reads; a bigger one is refused before it is read.
  std::size_t max_upload_bytes = std::size_t{64} << 20;
};

// The flags of argv, or nullopt with `message` set: the help text (and `exit_code` 0) for
// --help / --version, else what is wrong (and `exit_code` 2).
std::optional<ConsoleFlags> ParseConsoleFlags(int argc, char** argv, std::string* message,
                                              int* exit_code);

}  // namespace orthonet::console
