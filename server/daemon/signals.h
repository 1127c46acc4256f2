// The daemon's signals: SIGTERM and SIGINT stop it, SIGHUP reloads. They are blocked in every
// thread from the start of main() and taken by one thread's sigwait, so a signal never ends the
// process without its clean shutdown.
#pragma once

#include <functional>
#include <thread>

namespace orthonet {

// First thing in main(), before any thread starts: blocks SIGTERM, SIGINT and SIGHUP, and hands
// those that reach a library's thread started before that to the signal thread.
void BlockDaemonSignals();

// The signal thread: `reload()` on each SIGHUP; `stop(signal)` on the first SIGTERM or SIGINT,
// after which the thread ends.
std::thread StartSignalThread(std::function<void()> reload, std::function<void(int)> stop);

}  // namespace orthonet
