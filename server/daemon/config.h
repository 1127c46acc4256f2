// ServerConfig (app/server_config.h) from a config file and/or command-line flags.
// File syntax: one "key = value" per line, '#' starts a comment. Every key is also a flag:
// --key value or --key=value, with '-' for '_' (flags override the file). Each key is one typed
// entry of config.cpp's table (number with its range, bool, one of named values, "auto" or a
// value, text), which parses it, prints it, and documents it in --help and
// docs/configuration.md (orthonetd --help-markdown).
#pragma once

#include <optional>
#include <string>
#include <utility>

#include "app/server_config.h"
#include "orthonet/core/status.h"

namespace orthonet {

// What the command line asked for.
struct CommandLine {
  ServerConfig config;
  bool help = false;
  bool help_markdown = false;
  bool version = false;
  bool reencode = false;
  // --copy-memory FROM TO.
  std::optional<std::pair<std::string, std::string>> copy_memory;
};

// Parses the file (--config) and the flags, then checks the keys against each other (Validate).
StatusOr<CommandLine> ParseCommandLine(int argc, char** argv);
// What no single key can check on its own (TLS needs both files, min_points <= max_points, ...).
Status Validate(const ServerConfig& config);
std::string HelpText();
// docs/configuration.md: every key with its default, its values and what it does.
std::string HelpMarkdown();
// The effective configuration in config-file syntax (logged at start-up).
std::string DescribeConfig(const ServerConfig& config);

}  // namespace orthonet
