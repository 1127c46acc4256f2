// systemd service notifications (sd_notify, libsystemd): READY once the memory is loaded and the
// port is bound, STOPPING on shutdown, STATUS lines, and the watchdog keep-alive. All are no-ops
// when the daemon does not run under systemd (NOTIFY_SOCKET unset), e.g. in tests or a terminal.
#pragma once

#include <chrono>
#include <optional>
#include <string>

namespace orthonet::systemd {

void NotifyReady(const std::string& status);
void NotifyStopping();
void NotifyStatus(const std::string& status);
void NotifyWatchdog();
// The watchdog period systemd asks for (WatchdogSec=), if any.
std::optional<std::chrono::microseconds> WatchdogPeriod();

}  // namespace orthonet::systemd
