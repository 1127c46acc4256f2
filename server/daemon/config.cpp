#include "daemon/config.h"

#include "daemon/config_option.h"

#include "orthonet/storage/memory_store.h"

#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

#include "orthonet/core/encoders/encoder_defaults.h"
#include "orthonet/core/encoders/view_renderer.h"
#include "orthonet/core/status_macros.h"

namespace orthonet {
namespace {

using config::Option;
using config::Options;
using config::Str;

using settings::FlagOf;

const Option* FindOption(const std::string& key) { return settings::FindKey(Options(), key); }

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

Status ApplyFile(const std::string& path, ServerConfig& config) {
  std::ifstream in(path);
  if (!in) return NotFound("cannot read config file " + path);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    line = Trim(line);
    if (line.empty()) continue;
    const auto eq = line.find('=');
    const std::string where = path + ":" + std::to_string(number) + ": ";
    if (eq == std::string::npos) return InvalidArgument(where + "expected 'key = value'");
    const std::string key = Trim(line.substr(0, eq)), value = Trim(line.substr(eq + 1));
    const Option* o = FindOption(key);
    if (!o) return InvalidArgument(where + "unknown key '" + key + "' (see orthonetd --help)");
    if (Status s = o->set(config, value); !s.ok()) return InvalidArgument(where + s.message());
  }
  return Status::Ok();
}

}  // namespace

StatusOr<CommandLine> ParseCommandLine(int argc, char** argv) {
  CommandLine cl;
  std::vector<std::pair<std::string, std::string>> flags;
  std::string config_path;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      cl.help = true;
      continue;
    }
    if (arg == "--help-markdown") {
      cl.help_markdown = true;
      continue;
    }
    if (arg == "--version") {
      cl.version = true;
      continue;
    }
    if (arg == "--reencode") {
      cl.reencode = true;
      continue;
    }
    if (arg == "--copy-memory") {
      if (i + 2 >= argc) return InvalidArgument("--copy-memory needs FROM and TO");
      cl.copy_memory = {argv[i + 1], argv[i + 2]};
      i += 2;
      continue;
    }
    if (arg.rfind("--", 0) != 0) return InvalidArgument("unexpected argument '" + arg + "'");
    std::string key = arg.substr(2), value;
    if (auto eq = key.find('='); eq != std::string::npos) {
      value = key.substr(eq + 1);
      key.resize(eq);
    } else {
      if (i + 1 >= argc) return InvalidArgument("--" + key + " needs a value");
      value = argv[++i];
    }
    for (char& c : key) c = c == '-' ? '_' : c;
    if (key == "config") {
      config_path = value;
    } else if (!FindOption(key)) {
      return InvalidArgument("unknown option --" + key + " (see orthonetd --help)");
    } else {
      flags.emplace_back(key, value);
    }
  }
  if (!config_path.empty()) {
    ORTHONET_RETURN_IF_ERROR(ApplyFile(config_path, cl.config));
  }
  for (const auto& [key, value] : flags) {
    if (Status s = FindOption(key)->set(cl.config, value); !s.ok()) {
      return InvalidArgument("--" + FlagOf(key) + ": " + s.message());
    }
  }
  // --help and --version answer whatever else the command line says.
  if (!cl.help && !cl.help_markdown && !cl.version) ORTHONET_RETURN_IF_ERROR(Validate(cl.config));
  return cl;
}

Status Validate(const ServerConfig& c) {
  if (c.limits.min_points > c.limits.max_points) {
    return InvalidArgument("min_points (" + Str(c.limits.min_points) +
                           ") is larger than max_points (" + Str(c.limits.max_points) + ")");
  }
  // Each part's own ranges, as core checks them wherever it is used.
  for (const Status& s : {c.limits.Validate(), c.cleanup.Validate(), c.frame.Validate(),
                          c.encoder.Validate(), c.open_set.Validate(), c.scene.Validate()}) {
    if (!s.ok()) return s;
  }
  if (c.tls_cert.empty() != c.tls_key.empty()) {
    return InvalidArgument("TLS needs both tls_cert and tls_key");
  }
  if (!c.tls_client_ca.empty() && c.tls_cert.empty()) {
    return InvalidArgument("tls_client_ca needs tls_cert and tls_key");
  }
  return Status::Ok();
}

std::string HelpText() {
  std::ostringstream os;
  os << "orthonetd: OrthographicNet object category learning and recognition daemon (gRPC)\n\n"
        "usage: orthonetd [--config FILE] [--KEY VALUE ...]\n\n"
        "Serves orthonet.v1.Recognizer, grpc.health.v1.Health and server reflection. The learned\n"
        "memory lives in an SQLite file or a PostgreSQL database shared by several daemons;\n"
        "every Teach/Correct that returns OK is on disk.\n"
        "Stops cleanly on SIGTERM or SIGINT.\n\n"
        "  --config FILE   read 'key = value' lines from FILE; flags override it\n"
        "  --help          this text\n"
        "  --help-markdown the keys as a Markdown page (docs/configuration.md)\n"
        "  --version       print the version, the encoder's fingerprint and the model's sha256\n"
        "  --reencode      recompute every stored descriptor from the stored raw views with the\n"
        "                  configured encoder (after changing encoder settings), then exit;\n"
        "                  one transaction: all views or none\n"
        "  --copy-memory FROM TO\n"
        "                  copy the whole memory FROM (an SQLite file or postgresql:// URI) into\n"
        "                  the empty memory TO (either kind), check the copy by counts and\n"
        "                  descriptor checksums, then exit; stop the daemons writing FROM first\n\n"
        "keys (as flags: --key value, '-' or '_'), with defaults:\n";
  const ServerConfig defaults;
  for (const Option& o : Options()) {
    os << "  --" << FlagOf(o.key) << " (default " << o.get(defaults) << "; " << o.values
       << ")\n      " << o.help << "\n";
  }
  return os.str();
}

// A table cell: Markdown would read '|' as a column and '*' as emphasis.
std::string Cell(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|' || c == '*') out += '\\';
    out += c;
  }
  return out;
}

std::string HelpMarkdown() {
  std::ostringstream os;
  os << "<!-- Generated by `orthonetd --help-markdown` from server/daemon/config_table.cpp; do not "
        "edit. "
        "The test configuration_docs_current fails when it is stale. -->\n"
        "# Configuration\n\n"
        "```\northonetd [--config FILE] [--KEY VALUE ...]\n```\n\n"
        "A config file holds one `key = value` per line (`#` starts a comment); every key is also "
        "a flag, `--key value` or `--key=value`, with `-` or `_` (`--good-bins 7` = "
        "`good_bins = 7`). Flags override the file. orthonetd logs the configuration in force at "
        "start-up. It refuses a key it does not know or a value out of range, naming the file and "
        "line or the flag, and keys that contradict each other, naming both. The package's file is "
        "`/etc/orthonet/orthonetd.conf` ([deploy/orthonetd.conf](../deploy/orthonetd.conf)).\n\n"
        "Why the defaults are what they are, with the measurements: "
        "[evaluation.md](evaluation.md#the-defaults-and-what-they-cost); what the daemon does "
        "with them: [operations.md](operations.md).\n\n"
        "| key | default | values | what it does |\n| --- | --- | --- | --- |\n";
  const ServerConfig defaults;
  for (const Option& o : Options()) {
    std::string def = o.get(defaults);
    os << "| `" << o.key << "` | " << (def.empty() ? "(empty)" : "`" + def + "`") << " | "
       << Cell(o.values) << " | " << Cell(o.help) << " |\n";
  }
  return os.str();
}

std::string DescribeConfig(const ServerConfig& config) {
  std::ostringstream os;
  for (const Option& o : Options()) {
    // A password written into the database URI stays out of the log.
    os << o.key << " = "
       << (o.key == std::string_view("database") ? RedactedLocation(o.get(config)) : o.get(config))
       << "\n";
  }
  return os.str();
}

}  // namespace orthonet
