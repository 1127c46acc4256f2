#include "console_flags.h"

#include "common/whole_number.h"

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>

namespace orthonet::console {
namespace {

constexpr const char* kHelp = R"(Usage: orthonet-console [options]

The teaching console: a web page that shows what orthonetd finds in a frame and what its memory
holds, and teaches, corrects, renames and forgets with a click. It serves the page on loopback
and talks to the daemon through the C++ client library. Open http://127.0.0.1:8470/ in a browser.

The page asks for the operator's token (a daemon with tokens_file) and sends it with each
request; the console passes it to the daemon and never stores it.

Options:
  --listen HOST:PORT     where the page is served (default 127.0.0.1:8470). Any address other
                         than loopback offers the page, and so the memory, to that network.
  --target HOST:PORT     daemon address (default 127.0.0.1:50051, or $ORTHONET_TARGET)
  --timeout SECONDS      deadline of each daemon call (default 30)
  --client NAME          name stored with the views the page teaches (default orthonet-console)
  --tls-ca FILE          connect with TLS, trusting this CA (PEM) for the daemon's certificate
  --max-upload-mb N      largest frame the page may upload, MiB (default 64; at most 1024)
  -h, --help             this text
  --version              the version

Exit status: 0 after SIGINT or SIGTERM, 1 when the address cannot be bound, 2 on bad usage.
)";

std::optional<ConsoleFlags> Bad(const std::string& what, std::string* message, int* exit_code) {
  *message = "orthonet-console: " + what + " (see --help)";
  *exit_code = 2;
  return std::nullopt;
}

}  // namespace

std::optional<ConsoleFlags> ParseConsoleFlags(int argc, char** argv, std::string* message,
                                              int* exit_code) {
  ConsoleFlags flags;
  flags.client.timeout = std::chrono::seconds(30);
  flags.client.client_name = "orthonet-console";
  if (const char* target = std::getenv("ORTHONET_TARGET")) flags.target = target;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help" || arg == "--version") {
      *message = arg == "--version" ? std::string("orthonet-console ") + ORTHONET_VERSION : kHelp;
      *exit_code = 0;
      return std::nullopt;
    }
    if (arg != "--listen" && arg != "--target" && arg != "--timeout" && arg != "--client" &&
        arg != "--tls-ca" && arg != "--max-upload-mb") {
      return Bad("unknown option " + arg, message, exit_code);
    }
    if (i + 1 >= argc) return Bad(arg + " needs a value", message, exit_code);
    const std::string v = argv[++i];
    if (arg == "--listen") {
      const std::size_t colon = v.rfind(':');
      const auto port =
          colon == std::string::npos ? std::nullopt : WholeNumber<int>(v.substr(colon + 1));
      if (!port || *port > 65535 || colon == 0) {
        return Bad("--listen needs HOST:PORT, got '" + v + "'", message, exit_code);
      }
      flags.listen_host = v.substr(0, colon);
      // [::1]:8470: the brackets are the URL's, not the address's.
      if (flags.listen_host.size() > 2 && flags.listen_host.front() == '[' &&
          flags.listen_host.back() == ']') {
        flags.listen_host = flags.listen_host.substr(1, flags.listen_host.size() - 2);
      }
      flags.listen_port = *port;
    } else if (arg == "--target") {
      flags.target = v;
    } else if (arg == "--timeout") {
      const auto seconds = WholeNumber<double>(v);
      if (!seconds || *seconds <= 0) {
        return Bad("--timeout needs a number of seconds > 0, got '" + v + "'", message, exit_code);
      }
      flags.client.timeout = std::chrono::milliseconds(static_cast<long>(*seconds * 1000));
    } else if (arg == "--client") {
      flags.client.client_name = v;
    } else if (arg == "--tls-ca") {
      std::ifstream in(v);
      if (!in) return Bad("cannot read --tls-ca " + v, message, exit_code);
      flags.client.tls_root_ca.assign(std::istreambuf_iterator<char>(in), {});
    } else {
      const auto mib = WholeNumber<std::size_t>(v);
      if (!mib || *mib == 0 || *mib > 1024) {
        return Bad("--max-upload-mb needs a number from 1 to 1024, got '" + v + "'", message,
                   exit_code);
      }
      flags.max_upload_bytes = *mib << 20;
    }
  }
  // A frame's answer carries its objects' point indices (a 640x480 frame: up to 1.2 MB).
  flags.client.max_message_bytes =
      static_cast<int>(std::max<std::size_t>(flags.max_upload_bytes + (16 << 20), 64 << 20));
  return flags;
}

}  // namespace orthonet::console
