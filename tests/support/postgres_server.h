// PostgresServer: a real, throwaway PostgreSQL cluster for the integration and storage tests. It
// lives in a folder of the test's, listens on a free loopback port, and can be stopped cleanly,
// restarted, or killed like a crash (SIGKILL of every server process) and started again.
//
// PostgreSQL refuses to run as root, and the tests (and CI) do: as root, initdb and the server
// run as `nobody`, which must be able to reach the test's folder (every folder above it must be
// searchable by others; /tmp is). Clients (psql, createdb, pg_isready) run as the test itself.
#pragma once

#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <pwd.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/shm.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/types.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "free_port.h"

namespace orthonet::testing {

class PostgresServer {
 public:
  // dir: a fresh folder owned by the test (e.g. from FreshTestDir); the cluster lives in
  // dir/pgdata, its unix socket in dir/socket, its log in dir/postgres.log.
  explicit PostgresServer(std::filesystem::path dir)
      : dir_(std::move(dir)),
        data_(dir_ / "pgdata"),
        socket_dir_(dir_ / "socket"),
        log_(dir_ / "postgres.log"),
        port_(FreeLoopbackPort()) {
    if (::geteuid() == 0) {
      if (const passwd* pw = ::getpwnam("nobody")) {
        uid_ = pw->pw_uid;
        gid_ = pw->pw_gid;
      }
    }
  }
  PostgresServer(const PostgresServer&) = delete;
  PostgresServer& operator=(const PostgresServer&) = delete;

  // Stops a running server in immediate mode (no checkpoint: the test is over) and removes what
  // a killed one leaves outside the folder (its System V segment, a short socket folder).
  ~PostgresServer() {
    if (Running()) {
      ::kill(pid_, SIGQUIT);
      if (!WaitExit(std::chrono::seconds(10))) KillCluster();
    }
    WaitDetached(std::chrono::seconds(10));
    RemoveStaleSegment();
    std::error_code ec;
    if (own_socket_dir_) std::filesystem::remove_all(socket_dir_, ec);
  }

  // nullopt when the server binaries exist, else why not (for GTEST_SKIP).
  static std::optional<std::string> Unavailable() {
    if (::geteuid() == 0 && ::getpwnam("nobody") == nullptr) {
      return "PostgreSQL refuses to run as root and there is no 'nobody' user to run it as";
    }
    if (!BinDir()) {
      return "PostgreSQL server binaries (initdb, postgres, psql, createdb, pg_isready) found "
             "neither in /usr/lib/postgresql/15/bin nor in `pg_config --bindir`: install "
             "postgresql-15";
    }
    return std::nullopt;
  }

  // initdb, once (a folder that holds a cluster already is kept).
  bool Init() {
    if (!Prepare()) return false;
    if (std::filesystem::exists(data_ / "PG_VERSION")) return true;
    const Outcome r = Run({Bin("initdb"), "-D", data_.string(), "-A", "trust", "-U", "orthonet",
                           "--no-sync", "-E", "UTF8", "--locale=C", "--no-instructions"},
                          /*as_server=*/true, /*to_log=*/true, std::chrono::seconds(120));
    if (!r.ok()) return Fail("Init(): initdb failed (" + Describe(r) + ")");
    return true;
  }

  // Starts postgres itself (not through pg_ctl: Kill() needs the postmaster's pid) on
  // 127.0.0.1:port() and waits until it accepts connections, which after a Kill() includes its
  // crash recovery. The server shuts down when the calling thread ends (PR_SET_PDEATHSIG), so
  // call it from the test's own thread, not from a short-lived one.
  bool Start() {
    if (Running()) return true;
    if (!Prepare()) return false;
    if (!std::filesystem::exists(data_ / "PG_VERSION")) {
      return Fail("Start(): no cluster in " + data_.string() + " (call Init() first)");
    }
    if (!WaitDetached(std::chrono::seconds(10))) {
      return Fail("Start(): processes of an earlier server still attach its shared memory");
    }
    for (int attempt = 1;; ++attempt) {
      const auto from = LogSize();
      if (StartOnce()) {
        started_ = true;
        return true;
      }
      if (attempt == 3) return false;
      const std::string log = LogFrom(from);
      if (!started_ && log.find("could not create any TCP/IP sockets") != std::string::npos) {
        // Someone took the free port between its choice and now; it is fixed once it served.
        port_ = FreeLoopbackPort();
      } else if (log.find("pre-existing shared memory block") != std::string::npos) {
        std::this_thread::sleep_for(std::chrono::seconds(1));
      } else {
        return false;
      }
    }
  }

  // A fast shutdown, as `pg_ctl stop -m fast` does it (SIGINT to the postmaster), and waits:
  // pg_ctl would refuse to run as root, and only the parent can reap the postmaster.
  bool Stop() {
    if (!Running()) return Fail("Stop(): the server is not running");
    ::kill(pid_, SIGINT);
    if (!WaitExit(std::chrono::seconds(60))) {
      KillCluster();
      WaitDetached(std::chrono::seconds(10));
      return Fail("Stop(): postgres did not shut down within 60 s; killed it");
    }
    if (!WIFEXITED(exit_status_) || WEXITSTATUS(exit_status_) != 0) {
      return Fail("Stop(): postgres " + DescribeStatus(exit_status_));
    }
    if (!WaitDetached(std::chrono::seconds(10))) {
      return Fail("Stop(): processes of the server still attach its shared memory");
    }
    return true;
  }

  // A crash: SIGKILL of the postmaster and all its children, then waits until none is left (a
  // later Start() would refuse the data folder while one still attaches the shared memory).
  bool Kill() {
    if (!Running()) return Fail("Kill(): the server is not running");
    KillCluster();
    if (!WaitDetached(std::chrono::seconds(10))) {
      return Fail("Kill(): processes of the killed server still attach its shared memory");
    }
    return true;
  }

  bool Restart() { return Stop() && Start(); }

  bool CreateDatabase(const std::string& name) {
    const Outcome r = Client({Bin("createdb"), "-h", "127.0.0.1", "-p", std::to_string(port_), "-U",
                              "orthonet", "-w", "--", name});
    if (!r.ok()) return Fail("CreateDatabase(" + name + "): createdb failed (" + Describe(r) + ")");
    return true;
  }

  std::string Url(const std::string& database) const {
    return "postgresql://orthonet@127.0.0.1:" + std::to_string(port_) + "/" + database;
  }
  int port() const { return port_; }
  // The last failure, with the tail of postgres.log.
  const std::string& error() const { return error_; }

  // Runs `sql` with psql -At on `database` and returns its stdout less the last newline ("1" for
  // "select 1"); nullopt on failure (see error()).
  std::optional<std::string> Query(const std::string& database, const std::string& sql) const {
    const Outcome r =
        Client({Bin("psql"), "-X", "-q", "-A", "-t", "-v", "ON_ERROR_STOP=1", "-h", "127.0.0.1",
                "-p", std::to_string(port_), "-U", "orthonet", "-w", "-d", database, "-c", sql});
    if (!r.ok()) {
      Fail("Query(" + database + ", " + sql + "): psql failed (" + Describe(r) + ")");
      return std::nullopt;
    }
    std::string out = r.out;
    if (!out.empty() && out.back() == '\n') out.pop_back();
    return out;
  }

 private:
  struct Outcome {
    bool finished = false;  // exited by itself within the time limit
    int status = 0;         // from waitpid
    std::string out, err;
    bool ok() const { return finished && WIFEXITED(status) && WEXITSTATUS(status) == 0; }
  };
  struct Segment {
    long key = 0;
    long id = -1;
  };

  static bool Executable(const std::filesystem::path& p) { return ::access(p.c_str(), X_OK) == 0; }

  // The folder with initdb, postgres and the clients; looked up once per process.
  static const std::optional<std::filesystem::path>& BinDir() {
    static const std::optional<std::filesystem::path> dir = [] {
      const auto complete = [](const std::filesystem::path& d) {
        for (const char* tool : {"initdb", "postgres", "psql", "createdb", "pg_isready"}) {
          if (!Executable(d / tool)) return false;
        }
        return true;
      };
      std::optional<std::filesystem::path> found;
      if (complete("/usr/lib/postgresql/15/bin")) return found = "/usr/lib/postgresql/15/bin";
      const char* path = std::getenv("PATH");
      std::stringstream dirs(path != nullptr ? path : "/usr/bin:/bin");
      for (std::string d; std::getline(dirs, d, ':');) {
        const auto pg_config = std::filesystem::path(d.empty() ? "." : d) / "pg_config";
        if (!Executable(pg_config)) continue;
        const Outcome r =
            RunAs({pg_config.string(), "--bindir"}, "/", 0, 0, "", std::chrono::seconds(10));
        std::string bin = r.out;
        while (!bin.empty() && (bin.back() == '\n' || bin.back() == ' ')) bin.pop_back();
        if (r.ok() && !bin.empty() && complete(bin)) found = bin;
        break;
      }
      return found;
    }();
    return dir;
  }
  static std::string Bin(const char* tool) {
    return BinDir() ? (*BinDir() / tool).string() : std::string(tool);
  }

  // fork + execve with a fixed environment; as uid (when not 0) after setgroups/setgid/setuid.
  // Output goes to `log` (appended) when given, else to out_fd/err_fd. The postmaster (`server`)
  // gets its own process group, so that a terminal's signals for the test do not reach it, and
  // SIGQUIT (immediate shutdown) when the thread that started it ends, so that a crashed or
  // timed-out test leaves no server behind.
  static pid_t Spawn(std::vector<std::string> args, const std::string& cwd, uid_t uid, gid_t gid,
                     const std::string& log, bool server, int out_fd, int err_fd) {
    std::vector<std::string> env = {"LC_ALL=C", "PATH=/usr/bin:/bin", "HOME=" + cwd,
                                    "PGCONNECT_TIMEOUT=10"};
    // Everything is built before fork: the test may have threads, so the child only makes
    // async-signal-safe calls.
    std::vector<char*> argv, envp;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    for (auto& e : env) envp.push_back(e.data());
    envp.push_back(nullptr);
    const std::string cd_failed = "PostgresServer: uid " + std::to_string(uid) + " cannot enter " +
                                  cwd + " (every folder above it must be searchable by it)\n";
    const std::string exec_failed = "PostgresServer: cannot execute " + args[0] + "\n";
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid != 0) {
      if (pid > 0 && server) ::setpgid(pid, pid);  // in both: whichever runs first
      return pid;
    }
    if (server) ::setpgid(0, 0);
    const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    if (null_fd >= 0) ::dup2(null_fd, 0);
    if (!log.empty()) {
      // Opened before the privileges go: the server user need not be able to create it.
      out_fd = err_fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
      if (out_fd < 0) ::_exit(125);
    }
    ::dup2(out_fd, 1);
    ::dup2(err_fd, 2);
    if (uid != 0 && (::setgroups(0, nullptr) != 0 || ::setgid(gid) != 0 || ::setuid(uid) != 0)) {
      ::_exit(126);
    }
    if (server) {
      // After setuid, which clears it; the parent may already be gone.
      ::prctl(PR_SET_PDEATHSIG, SIGQUIT);
      if (::getppid() != parent) ::_exit(0);
    }
    if (::chdir(cwd.c_str()) != 0) {
      (void)!::write(2, cd_failed.data(), cd_failed.size());
      ::_exit(126);
    }
#ifdef SYS_close_range
    ::syscall(SYS_close_range, 3U, ~0U, 0U);  // the test's sockets and pipes stay with the test
#endif
    ::execve(argv[0], argv.data(), envp.data());
    (void)!::write(2, exec_failed.data(), exec_failed.size());
    ::_exit(127);
  }

  // Runs a command to its end (killed after `limit`), capturing stdout and stderr unless `log`.
  static Outcome RunAs(const std::vector<std::string>& args, const std::string& cwd, uid_t uid,
                       gid_t gid, const std::string& log, std::chrono::seconds limit) {
    Outcome o;
    int out[2] = {-1, -1}, err[2] = {-1, -1};
    if (log.empty() && (::pipe2(out, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0)) {
      for (int fd : {out[0], out[1], err[0], err[1]}) {
        if (fd >= 0) ::close(fd);
      }
      o.err = "pipe failed";
      return o;
    }
    const pid_t pid = Spawn(args, cwd, uid, gid, log, false, out[1], err[1]);
    if (out[1] >= 0) ::close(out[1]);
    if (err[1] >= 0) ::close(err[1]);
    if (pid < 0) {
      if (out[0] >= 0) ::close(out[0]);
      if (err[0] >= 0) ::close(err[0]);
      o.err = "fork failed";
      return o;
    }
    const auto end = std::chrono::steady_clock::now() + limit;
    const auto left_ms = [&] {
      return static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                  end - std::chrono::steady_clock::now())
                                  .count());
    };
    pollfd fds[2] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}};
    int open = (out[0] >= 0) + (err[0] >= 0);
    char buf[4096];
    while (open > 0 && left_ms() > 0) {
      const int n = ::poll(fds, 2, left_ms());
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      for (int i = 0; i < 2; ++i) {
        if (fds[i].fd < 0 || fds[i].revents == 0) continue;
        const ssize_t r = ::read(fds[i].fd, buf, sizeof buf);
        if (r > 0) {
          (i == 0 ? o.out : o.err).append(buf, static_cast<size_t>(r));
        } else if (r == 0 || errno != EINTR) {
          ::close(fds[i].fd);
          fds[i].fd = -1;
          --open;
        }
      }
    }
    for (auto& f : fds) {
      if (f.fd >= 0) ::close(f.fd);
    }
    for (;;) {
      int status = 0;
      const pid_t r = ::waitpid(pid, &status, WNOHANG);
      if (r == pid) {
        o.finished = true;
        o.status = status;
        return o;
      }
      if (r < 0 && errno != EINTR) return o;
      if (left_ms() <= 0) {
        ::kill(pid, SIGKILL);
        while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
        }
        o.err += "[killed after " + std::to_string(limit.count()) + " s]";
        return o;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  Outcome Run(const std::vector<std::string>& args, bool as_server, bool to_log,
              std::chrono::seconds limit) const {
    return RunAs(args, dir_.string(), as_server ? uid_ : 0, as_server ? gid_ : 0,
                 to_log ? log_.string() : "", limit);
  }
  Outcome Client(const std::vector<std::string>& args) const {
    return Run(args, false, false, std::chrono::seconds(60));
  }

  static std::string DescribeStatus(int status) {
    if (WIFEXITED(status)) return "exited with " + std::to_string(WEXITSTATUS(status));
    if (WIFSIGNALED(status)) return "killed by signal " + std::to_string(WTERMSIG(status));
    return "status " + std::to_string(status);
  }
  static std::string Describe(const Outcome& o) {
    std::string s = o.finished ? DescribeStatus(o.status) : "did not finish";
    std::string err = o.err;
    while (!err.empty() && err.back() == '\n') err.pop_back();
    if (!err.empty()) s += ": " + err;
    return s;
  }

  bool Fail(const std::string& what) const {
    error_ = what + "\n---- tail of " + log_.string() + " ----\n" + LogFrom(LogSize() - 4000);
    return false;
  }
  long LogSize() const {
    std::error_code ec;
    const auto size = std::filesystem::file_size(log_, ec);
    return ec ? 0 : static_cast<long>(size);
  }
  std::string LogFrom(long offset) const {
    std::ifstream in(log_, std::ios::binary);
    if (offset > 0) in.seekg(offset);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

  // The test's folder, the cluster's and the socket's, owned by the server user.
  bool Prepare() {
    if (auto why = Unavailable()) return Fail(*why);
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(dir_, ec);
    if (ec) return Fail("cannot create " + dir_.string() + ": " + ec.message());
    struct stat st {};
    if (uid_ != 0 && ::stat(dir_.c_str(), &st) == 0 && (st.st_mode & S_IXOTH) == 0) {
      ::chmod(dir_.c_str(), (st.st_mode & 07777) | S_IXOTH);  // the server user must enter it
    }
    // postgres refuses a socket path beyond sun_path: a long test name gets a short folder.
    if (!own_socket_dir_ &&
        (socket_dir_ / ".s.PGSQL.65535").string().size() >= sizeof(sockaddr_un{}.sun_path)) {
      std::string short_dir = "/tmp/orthonet-pg-XXXXXX";
      if (::mkdtemp(short_dir.data()) == nullptr) return Fail("mkdtemp failed");
      socket_dir_ = short_dir;
      own_socket_dir_ = true;
    }
    for (const auto& d : {data_, socket_dir_}) {
      fs::create_directories(d, ec);
      if (ec) return Fail("cannot create " + d.string() + ": " + ec.message());
      if (d == data_ && ::chmod(d.c_str(), 0700) != 0) return Fail("cannot chmod " + d.string());
      if (uid_ != 0 && ::chown(d.c_str(), uid_, gid_) != 0) {
        return Fail("cannot chown " + d.string() + " to uid " + std::to_string(uid_));
      }
    }
    return true;
  }

  bool StartOnce() {
    // fsync stays on: the storage tests check durability across Kill().
    std::vector<std::string> args = {Bin("postgres"), "-D", data_.string(), "-p",
                                     std::to_string(port_)};
    const std::vector<std::string> settings = {
        "listen_addresses=127.0.0.1", "unix_socket_directories=\"" + socket_dir_.string() + "\"",
        "fsync=on", "max_connections=100"};
    for (const auto& setting : settings) args.insert(args.end(), {"-c", setting});
    pid_ = Spawn(args, dir_.string(), uid_, gid_, log_.string(), /*server=*/true, -1, -1);
    if (pid_ < 0) return Fail("Start(): fork failed");
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    for (;;) {
      if (!Running()) {
        return Fail("Start(): postgres " + DescribeStatus(exit_status_) + " during start-up");
      }
      // Like pg_ctl -w: postmaster.pid says "ready" once postgres accepts connections (after
      // any crash recovery). Polling with pg_isready instead would fill the log with a FATAL
      // "the database system is starting up" per try. pg_isready then confirms the TCP port.
      const auto status = PostmasterStatus();
      if (!status || *status == "ready") {
        const Outcome r =
            Run({Bin("pg_isready"), "-q", "-h", "127.0.0.1", "-p", std::to_string(port_), "-U",
                 "orthonet", "-d", "postgres", "-t", "2"},
                false, false, std::chrono::seconds(5));
        if (r.ok()) return true;
      }
      if (std::chrono::steady_clock::now() > end) {
        KillCluster();
        WaitDetached(std::chrono::seconds(10));
        return Fail("Start(): postgres did not accept connections within 30 s; killed it");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(status ? 10 : 100));
    }
  }

  // Line 8 of postmaster.pid ("starting", "ready", ...) when line 1 names our postmaster (a
  // killed one's file stays behind), "" when not (yet); nullopt when the file cannot be read at
  // all (root without CAP_DAC_OVERRIDE): then only pg_isready can tell.
  std::optional<std::string> PostmasterStatus() const {
    std::ifstream in(data_ / "postmaster.pid");
    if (!in && errno == EACCES) return std::nullopt;
    std::vector<std::string> lines;
    for (std::string line; lines.size() < 8 && std::getline(in, line);) lines.push_back(line);
    if (lines.size() < 8 || lines[0] != std::to_string(pid_)) return std::string();
    std::string status = lines[7];
    while (!status.empty() && status.back() == ' ') status.pop_back();
    return status;
  }

  // Whether the postmaster lives (reaps it when not).
  bool Running() {
    if (pid_ <= 0) return false;
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_ || (r < 0 && errno == ECHILD)) {
      exit_status_ = status;
      pid_ = -1;
      return false;
    }
    return true;
  }
  bool WaitExit(std::chrono::seconds limit) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (Running()) {
      if (std::chrono::steady_clock::now() > end) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return true;
  }

  // The pids whose parent is `ppid` (from /proc/*/stat, which any user may read).
  static std::vector<pid_t> ChildrenOf(pid_t ppid) {
    std::vector<pid_t> children;
    std::error_code ec;
    for (std::filesystem::directory_iterator it("/proc", ec), end; !ec && it != end;
         it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
      std::ifstream in(it->path() / "stat");
      std::string stat;
      std::getline(in, stat);
      const auto paren = stat.rfind(')');  // the command name may hold spaces and parentheses
      if (paren == std::string::npos) continue;
      std::istringstream fields(stat.substr(paren + 1));
      char state = 0;
      long parent = 0;
      if (fields >> state >> parent && parent == ppid) children.push_back(std::stol(name));
    }
    return children;
  }

  // SIGKILL of the postmaster and of every child it has: what a crash leaves. The postmaster is
  // stopped first so that it forks nothing while its children are listed; the children are
  // session leaders (postgres calls setsid in each), so their own children go with their group.
  // The test is a child subreaper meanwhile, so the orphans become its children and are reaped
  // here rather than left as zombies of an init that may not reap (as in some containers).
  void KillCluster() {
    if (pid_ <= 0) return;
    int subreaper = 0;
    ::prctl(PR_GET_CHILD_SUBREAPER, &subreaper);
    if (subreaper == 0) ::prctl(PR_SET_CHILD_SUBREAPER, 1);
    ::kill(pid_, SIGSTOP);
    int status = 0;
    pid_t r;
    do {
      r = ::waitpid(pid_, &status, WUNTRACED);
    } while (r < 0 && errno == EINTR);
    std::vector<pid_t> children;
    if (r == pid_ && WIFSTOPPED(status)) {  // else it is gone already (and reaped)
      children = ChildrenOf(pid_);
      for (const pid_t child : children) {
        ::kill(-child, SIGKILL);
        ::kill(child, SIGKILL);
      }
      ::kill(pid_, SIGKILL);
      while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
      }
    }
    exit_status_ = status;
    pid_ = -1;
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    for (const pid_t child : children) {
      int child_status = 0;
      while (::waitpid(child, &child_status, WNOHANG) == 0 &&
             std::chrono::steady_clock::now() < end) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    }
    if (subreaper == 0) ::prctl(PR_SET_CHILD_SUBREAPER, 0);
  }

  // The cluster's System V segment as postmaster.pid names it (line 7: key and id); every server
  // process attaches it, and postgres refuses the data folder while one does.
  std::optional<Segment> ClusterSegment() const {
    std::ifstream in(data_ / "postmaster.pid");
    std::string line;
    for (int i = 0; i < 7 && std::getline(in, line); ++i) {
    }
    Segment s;
    if (!in || !(std::istringstream(line) >> s.key >> s.id)) return std::nullopt;
    return s;
  }
  // How many processes attach the segment (from /proc/sysvipc/shm, which needs no capability
  // even for another user's segment); -1 when it is gone.
  static int Attachments(const Segment& s) {
    std::ifstream in("/proc/sysvipc/shm");
    std::string line;
    std::getline(in, line);  // the header
    while (std::getline(in, line)) {
      std::istringstream fields(line);
      long key = 0, id = 0, perms = 0, size = 0, cpid = 0, lpid = 0, nattch = 0;
      if (fields >> key >> id >> perms >> size >> cpid >> lpid >> nattch && key == s.key &&
          id == s.id) {
        return static_cast<int>(nattch);
      }
    }
    return -1;
  }
  bool WaitDetached(std::chrono::seconds limit) const {
    const auto segment = ClusterSegment();
    if (!segment) return true;
    const auto end = std::chrono::steady_clock::now() + limit;
    while (Attachments(*segment) > 0) {
      if (std::chrono::steady_clock::now() > end) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return true;
  }
  // A killed server's segment outlives it (the next postgres would remove it); removed as its
  // owner, since root in a container may lack CAP_IPC_OWNER.
  void RemoveStaleSegment() const {
    const auto segment = ClusterSegment();
    if (!segment || Attachments(*segment) != 0) return;
    const pid_t pid = ::fork();
    if (pid == 0) {
      if (uid_ != 0 &&
          (::setgroups(0, nullptr) != 0 || ::setgid(gid_) != 0 || ::setuid(uid_) != 0)) {
        ::_exit(1);
      }
      ::_exit(::shmctl(static_cast<int>(segment->id), IPC_RMID, nullptr) == 0 ? 0 : 1);
    }
    int status = 0;
    if (pid > 0) {
      while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
    }
  }

  std::filesystem::path dir_, data_, socket_dir_, log_;
  bool own_socket_dir_ = false;
  int port_ = 0;
  bool started_ = false;  // served once: the port stays
  uid_t uid_ = 0;         // the server user; 0: the test's own
  gid_t gid_ = 0;
  pid_t pid_ = -1;  // the postmaster
  int exit_status_ = 0;
  mutable std::string error_;
};

}  // namespace orthonet::testing
