// DaemonProcess: runs the real orthonetd binary for integration tests, on a free loopback port
// with a database file of the test's choosing, and stops it gently (SIGTERM) or not (SIGKILL).
#pragma once

#include <arpa/inet.h>
#include <fcntl.h>
#include <grp.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "build_paths.h"
#include "free_port.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace orthonet::testing {

// How long a test waits for a daemon to serve, to exit, or to answer one call: generous, since a
// sanitized daemon loading a large memory or running a Teach through the real CNN takes seconds;
// it costs nothing when the daemon is quick. Tests of deadlines set their own.
inline constexpr std::chrono::seconds kDaemonWait{120};

class DaemonProcess {
 public:
  DaemonProcess(std::string binary, std::string database, std::string log_path)
      : binary_(std::move(binary)), database_(std::move(database)), log_(std::move(log_path)) {}
  ~DaemonProcess() { Kill(); }

  std::string target() const { return "127.0.0.1:" + std::to_string(port_); }
  pid_t pid() const { return pid_; }

  // No file the next Start()ed daemon writes may grow beyond this many bytes (0 = no limit).
  void SetFileSizeLimit(rlim_t bytes) { file_size_limit_ = bytes; }
  // The next Start()ed daemon runs as this user and group (needs root; 0 = as the test itself).
  void SetUser(uid_t uid, gid_t gid) {
    uid_ = uid;
    gid_ = gid;
  }

  // Starts orthonetd; extra arguments are appended to the command line. The daemon suites run
  // the weight-free GOOD unless `extra` names an encoder (a later flag wins; this flag also wins
  // over an `encoder =` line of a --config file): they test the service, and the CNN's forwards
  // would cost seconds per call under the sanitizers. The daemon's own default (cnn) is run by
  // the README and API walkthroughs, the model lookup and the package test.
  void Start(const std::vector<std::string>& extra = {}) {
    port_ = FreeLoopbackPort();
    extra_ = extra;
    std::vector<std::string> args = {binary_,   "--listen",  target(), "--database",
                                     database_, "--encoder", "good"};
    args.insert(args.end(), extra.begin(), extra.end());
    pid_ = ::fork();
    if (pid_ == 0) {
      if (file_size_limit_ > 0) {
        // Writes past the limit fail with EFBIG instead of raising SIGXFSZ: a disk that is full.
        ::signal(SIGXFSZ, SIG_IGN);
        const rlimit limit{file_size_limit_, file_size_limit_};
        ::setrlimit(RLIMIT_FSIZE, &limit);
      }
      const int fd = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      // After the log is open: the unprivileged daemon need not be able to create it.
      if (uid_ != 0 &&
          (::setgroups(0, nullptr) != 0 || ::setgid(gid_) != 0 || ::setuid(uid_) != 0)) {
        ::_exit(126);
      }
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(binary_.c_str(), argv.data());
      ::_exit(127);
    }
  }

  // Waits until grpc.health.v1 says SERVING; false after the timeout or if the process died.
  bool WaitServing(std::chrono::seconds timeout = kDaemonWait) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    int moves = 0;
    while (std::chrono::steady_clock::now() < end) {
      if (!Running()) {
        // The free port was taken between FreeLoopbackPort and the daemon's bind (by a daemon
        // of a suite running beside this one): the daemon refused it; another port.
        if (Decode(exit_status_) == 1 && moves++ < 3 &&
            Log().find("cannot listen on " + target()) != std::string::npos) {
          Start(extra_);
          continue;
        }
        return false;
      }
      // A fresh channel per attempt: a failed connect would otherwise back off for seconds.
      auto stub = grpc::health::v1::Health::NewStub(
          grpc::CreateChannel(target(), grpc::InsecureChannelCredentials()));
      grpc::ClientContext ctx;
      ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(500));
      grpc::health::v1::HealthCheckRequest req;
      grpc::health::v1::HealthCheckResponse resp;
      if (stub->Check(&ctx, req, &resp).ok() &&
          resp.status() == grpc::health::v1::HealthCheckResponse::SERVING) {
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }

  bool Running() {
    if (pid_ <= 0) return false;
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      exit_status_ = status;
      pid_ = -1;
      return false;
    }
    return true;
  }

  // SIGTERM and wait; returns the exit code (or -signal).
  int Stop() { return Signal(SIGTERM); }
  // SIGKILL and wait: no chance to flush anything.
  int Kill() { return Signal(SIGKILL); }

  // Waits for a process that exits by itself (e.g. refused start-up); returns its exit code.
  int WaitExit(std::chrono::seconds timeout = kDaemonWait) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (Running() && std::chrono::steady_clock::now() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (Running()) return Kill();
    return Decode(exit_status_);
  }

  std::string Log() const {
    std::ifstream in(log_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

 private:
  static int Decode(int status) {
    return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
  }
  int Signal(int sig) {
    if (pid_ <= 0) return Decode(exit_status_);
    // Under ThreadSanitizer a SIGTERM can be lost: the kernel may deliver it to a library's
    // uninstrumented thread that left it unblocked (daemon/signals.cpp), where TSan defers the
    // forwarding handler until that thread next calls an intercepted function, which a thread
    // parked in a raw futex never does (seen once in CI: the signal thread still in sigwait
    // after 8 minutes, a second SIGTERM stopped it cleanly). A SIGTERM the daemon has not logged
    // within 5 s is therefore sent again; one it logged is never repeated.
    const std::size_t seen = sig == SIGTERM ? Count(Log(), "received SIGTERM") : 0;
    ::kill(pid_, sig);
    int status = 0;
    for (int tries = 1;; ++tries) {
      const auto resend = std::chrono::steady_clock::now() + std::chrono::seconds(5);
      pid_t r = 0;
      while ((r = ::waitpid(pid_, &status, WNOHANG)) == 0 &&
             std::chrono::steady_clock::now() < resend) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      if (r != 0) break;
      const bool lost = sig == SIGTERM && tries < 10 && Count(Log(), "received SIGTERM") == seen;
      if (!lost) {
        ::waitpid(pid_, &status, 0);  // it is stopping: wait as long as it takes
        break;
      }
      ::kill(pid_, sig);
    }
    pid_ = -1;
    exit_status_ = status;
    return Decode(status);
  }
  static std::size_t Count(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) {
      ++n;
    }
    return n;
  }

  std::string binary_, database_, log_;
  int port_ = 0;
  rlim_t file_size_limit_ = 0;
  uid_t uid_ = 0;
  gid_t gid_ = 0;
  pid_t pid_ = -1;
  int exit_status_ = 0;
  std::vector<std::string> extra_;  // the last Start's arguments
};

}  // namespace orthonet::testing
