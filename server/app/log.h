// Logging for the daemon, behind a narrow interface: spdlog's headers are slow to compile, so only
// rpc_log.cpp and main.cpp include them.
#pragma once

#include <string>
#include <string_view>

namespace orthonet::log {

// Configures the default logger: plain lines on stderr (journald adds its own timestamps when the
// daemon runs under systemd). Returns false for an unknown level.
bool Setup(const std::string& level);

void Info(std::string_view message);
void Warn(std::string_view message);
void Error(std::string_view message);

// One line per RPC: method, peer, status code name, latency, detail.
void Rpc(std::string_view method, std::string_view peer, std::string_view code, double millis,
         std::string_view detail);

}  // namespace orthonet::log
