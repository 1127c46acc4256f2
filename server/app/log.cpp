#include "app/log.h"

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

namespace orthonet::log {

bool Setup(const std::string& level) {
  auto logger = spdlog::stderr_logger_mt("orthonetd");
  // Under systemd (JOURNAL_STREAM is set) journald timestamps the lines itself.
  logger->set_pattern(std::getenv("JOURNAL_STREAM") ? "[%l] %v" : "%Y-%m-%dT%H:%M:%S.%e [%l] %v");
  spdlog::set_default_logger(logger);
  const auto lvl = spdlog::level::from_str(level);
  if (lvl == spdlog::level::off && level != "off") return false;
  spdlog::set_level(lvl);
  spdlog::flush_on(spdlog::level::info);
  return true;
}

void Info(std::string_view message) { spdlog::info("{}", message); }
void Warn(std::string_view message) { spdlog::warn("{}", message); }
void Error(std::string_view message) { spdlog::error("{}", message); }

void Rpc(std::string_view method, std::string_view peer, std::string_view code, double millis,
         std::string_view detail) {
  if (code == "OK") {
    spdlog::info("rpc {} peer={} status={} latency_ms={:.1f} {}", method, peer, code, millis,
                 detail);
  } else {
    spdlog::warn("rpc {} peer={} status={} latency_ms={:.1f} {}", method, peer, code, millis,
                 detail);
  }
}

}  // namespace orthonet::log
