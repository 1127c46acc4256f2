// orthonet-console: the teaching console (console_server.h). Serves until SIGINT or SIGTERM.
#include <signal.h>

#include <iostream>
#include <thread>

#include "console_flags.h"
#include "console_server.h"

int main(int argc, char** argv) {
  std::string message;
  int exit_code = 0;
  std::optional<orthonet::console::ConsoleFlags> flags =
      orthonet::console::ParseConsoleFlags(argc, argv, &message, &exit_code);
  if (!flags) {
    (exit_code == 0 ? std::cout : std::cerr) << message << "\n";
    return exit_code;
  }
  // Signals are taken by one thread (sigwait), which stops the server from outside its loop.
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);
  signal(SIGPIPE, SIG_IGN);

  const std::string url =
      "http://" +
      (flags->listen_host.find(':') != std::string::npos ? "[" + flags->listen_host + "]"
                                                         : flags->listen_host) +
      ":" + std::to_string(flags->listen_port) + "/";
  const std::string target = flags->target;
  orthonet::console::ConsoleServer server(std::move(*flags));
  std::string error;
  if (!server.Bind(&error)) {
    std::cerr << "orthonet-console: " << error << "\n";
    return 1;
  }
  std::thread waiter([&] {
    int signal_number = 0;
    sigwait(&stop, &signal_number);
    std::cerr << "orthonet-console: stopping (signal " << signal_number << ")\n";
    server.Stop();
  });
  std::cerr << "orthonet-console: serving " << url << " for orthonetd at " << target << std::endl;
  server.Serve();
  // Serve also ends when the listening socket fails; the waiter then gets a signal of its own.
  pthread_kill(waiter.native_handle(), SIGTERM);
  waiter.join();
  return 0;
}
