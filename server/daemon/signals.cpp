#include "daemon/signals.h"

#include <pthread.h>

#include <atomic>
#include <csignal>
#include <utility>

namespace orthonet {
namespace {

// Threads that libraries start while they load, before main() blocks the signals, leave
// SIGTERM, SIGINT and SIGHUP unblocked (OpenBLAS's pool: OpenCV loads libblas.so.3, which is
// OpenBLAS wherever libopenblas0-pthread is installed), so the kernel may deliver them there,
// where the default action ends the process on the spot, without its clean shutdown. This
// handler, which only such threads can run, hands the signal to the signal thread's sigwait,
// or keeps it until that thread starts.
std::atomic<bool> signal_thread_ready{false};
pthread_t signal_thread;
std::atomic<int> early_signal{0};
void ForwardSignal(int sig) {
  if (signal_thread_ready.load(std::memory_order_acquire)) {
    pthread_kill(signal_thread, sig);
  } else {
    early_signal.store(sig);
  }
}

sigset_t DaemonSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGHUP);
  return set;
}

}  // namespace

void BlockDaemonSignals() {
  const sigset_t set = DaemonSignals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  struct sigaction forward {};
  forward.sa_handler = ForwardSignal;
  sigemptyset(&forward.sa_mask);
  for (int sig : {SIGTERM, SIGINT, SIGHUP}) sigaction(sig, &forward, nullptr);
}

std::thread StartSignalThread(std::function<void()> reload, std::function<void(int)> stop) {
  return std::thread([reload = std::move(reload), stop = std::move(stop)] {
    const sigset_t set = DaemonSignals();
    signal_thread = pthread_self();
    signal_thread_ready.store(true, std::memory_order_release);
    for (;;) {
      int sig = early_signal.exchange(0);
      if (sig == 0) sigwait(&set, &sig);
      if (sig == SIGHUP) {
        reload();
        continue;
      }
      stop(sig);
      return;
    }
  });
}

}  // namespace orthonet
