// orthonet-eval open-ended: the paper's simulated teacher against the in-process memory or a live
// orthonetd, with the metrics table (text or JSON) that tools/eval/open_ended_report.py plots.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>

#include "daemon_agent.h"
#include "eval_commands.h"
#include "eval_flags.h"
#include "memory_agent.h"
#include "open_ended_protocol.h"
#include "orthonet/core/geometry/pcd_decoder.h"

namespace orthonet {
namespace {

constexpr const char* kOpenEndedUsageHead =
    R"(usage: orthonet-eval open-ended --manifest FILE [options]

The simulated teacher of the paper's open-ended evaluation (section V-C). Every row of the
manifest (all splits) is in the instance pool. Runs `--experiments` experiments per method and
threshold, each with its own seed (seed + experiment index); the same seed gives the same
category and instance order to every method. Prints per experiment QCI, ALC, AIC, GCA, APA, the
stop reason and the time, then mean +- std per method.

options:
  --manifest FILE          CSV with columns path, category, split
  --encoder LIST           in-process methods: good, cnn, vfh (default good,cnn)
  --target HOST:PORT       instead, evaluate a live orthonetd through the C++ client library
                           (its encoder and settings are the daemon's; see GetMemoryInfo)
  --erase-daemon-memory    allow the evaluation to forget the categories the daemon holds when it
                           starts (without it a non-empty daemon memory is refused)
  --experiments N          experiments per method and threshold (default 10)
  --seed N                 seed of the first experiment (default 1)
  --initial-instances N    instances taught when a category is introduced (default 3)
  --threshold LIST         protocol threshold tau; a list runs each (default 0.67)
  --window-factor N        sliding window = N x learned categories (default 3)
  --give-up N              iterations after the window first fills without passing tau before
                           the teacher stops (default 100)
  --limit-per-class N      pool: at most the first N objects of each category (default all)
  --distance NAME          in-process: chi2 (default), js, l2, cosine
  --neighbours K           in-process: nearest views that decide; auto (default) = the
                           encoder's, as orthonetd (cnn 3, good and vfh 1: the paper's rule)
  --vote RULE              in-process, with K > 1: majority or local-mean; auto (default) = the
                           encoder's, as orthonetd (cnn local-mean, good and vfh majority)
  --stored-frames F        in-process: object (each taught view in its own frame) or all-signs
                           (under all four sign choices of its axes); auto (default) = the
                           encoder's, as orthonetd (cnn all-signs, good and vfh object)
  --unknown-distance D     in-process: auto (the encoder's calibrated default, as orthonetd),
                           0 (never unknown) or a distance
  --json                   print the result as JSON (with the iteration trace of experiment 1)
  --trace-all              JSON: the trace of every experiment
  --quiet                  no progress on stderr
)";

std::string OpenEndedUsageText() {
  return kOpenEndedUsageHead + EncoderFlagsUsage() + "\n" + kProtocolDefinitions + "\n";
}

int OpenEndedUsage(const std::string& e) {
  return UsageError("open-ended", e, OpenEndedUsageText());
}

std::string MethodName(const std::string& encoder) {
  if (encoder == "cnn") return "OrthographicNet-MobileNet-v2";
  if (encoder == "good") return "GOOD";
  if (encoder == "vfh") return "VFH";
  return encoder;
}

struct Run {
  std::string method, agent, encoder, fingerprint, distance;
  float unknown_distance = 0;
  std::size_t neighbours = 1;
  double threshold = 0;
  std::vector<ExperimentResult> experiments;
  std::string vote = "majority";
  std::string frames = "object";
};

struct Stat {
  double mean = 0, std = 0;
};

template <typename F>
Stat Summarise(const std::vector<ExperimentResult>& xs, F field) {
  Stat s;
  if (xs.empty()) return s;
  for (const auto& x : xs) s.mean += field(x);
  s.mean /= static_cast<double>(xs.size());
  for (const auto& x : xs) s.std += (field(x) - s.mean) * (field(x) - s.mean);
  s.std = std::sqrt(s.std / static_cast<double>(xs.size()));
  return s;
}

const std::vector<std::pair<std::string, double (*)(const ExperimentResult&)>> kMetrics = {
    {"qci", [](const ExperimentResult& r) { return static_cast<double>(r.qci); }},
    {"alc", [](const ExperimentResult& r) { return static_cast<double>(r.alc); }},
    {"aic", [](const ExperimentResult& r) { return r.aic; }},
    {"gca", [](const ExperimentResult& r) { return r.gca; }},
    {"apa", [](const ExperimentResult& r) { return r.apa; }},
    {"seconds", [](const ExperimentResult& r) { return r.seconds; }},
};

nlohmann::json ExperimentJson(const ExperimentResult& r, bool with_trace) {
  nlohmann::json j = {{"seed", r.seed},
                      {"qci", r.qci},
                      {"alc", r.alc},
                      {"aic", r.aic},
                      {"gca", r.gca},
                      {"apa", r.apa},
                      {"stop_reason", r.stop_reason},
                      {"seconds", r.seconds},
                      {"instances", r.instances}};
  for (const Introduction& i : r.introductions) {
    j["introductions"].push_back(
        {{"after_iteration", i.after_iteration}, {"category", i.category}});
  }
  if (with_trace) {
    // One row per iteration, in the order of trace_columns.
    j["trace_columns"] = {"asked",           "answer",  "correct",  "protocol_accuracy",
                          "global_accuracy", "learned", "evaluated"};
    for (const Iteration& it : r.trace) {
      j["trace"].push_back({it.asked, it.answer, it.correct, it.protocol_accuracy,
                            it.global_accuracy, it.learned, it.evaluated});
    }
  }
  return j;
}

}  // namespace

int OpenEndedCommand(int argc, char** argv) {
  std::string manifest_path, target;
  std::vector<std::string> encoders = {"good", "cnn"};
  std::vector<double> thresholds = {0.67};
  EncoderSettings settings = DefaultToolEncoderSettings();
  ProtocolOptions protocol;
  std::size_t experiments = 10, limit_per_class = 0;
  MemoryAgentSettings memory_settings;
  std::optional<float> unknown_distance;  // empty = auto
  // Unset: the encoder's (as orthonetd's "auto"). Not std::optional: GCC 12 sees it as maybe
  // uninitialised at -O2.
  std::size_t neighbours = 0;  // 0 = auto
  VoteRule vote = VoteRule::kMajority;
  bool vote_auto = true;
  StoredFrames frames = StoredFrames::kObject;
  bool frames_auto = true;
  bool json = false, trace_all = false, quiet = false, erase = false;
  try {
    for (int i = 2; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      if (a == "--manifest") {
        manifest_path = value();
      } else if (a == "--encoder") {
        encoders = SplitList(value());
      } else if (a == "--target") {
        target = value();
      } else if (a == "--erase-daemon-memory") {
        erase = true;
      } else if (a == "--experiments") {
        experiments = FlagNumber<std::size_t>(a, value());
      } else if (a == "--seed") {
        protocol.seed = FlagNumber<std::uint64_t>(a, value());
      } else if (a == "--initial-instances") {
        protocol.initial_instances = FlagNumber<std::size_t>(a, value());
      } else if (a == "--threshold") {
        thresholds.clear();
        for (const auto& t : SplitList(value())) thresholds.push_back(FlagNumber<double>(a, t));
      } else if (a == "--window-factor") {
        protocol.window_factor = FlagNumber<std::size_t>(a, value());
      } else if (a == "--give-up") {
        protocol.give_up = FlagNumber<std::size_t>(a, value());
      } else if (a == "--limit-per-class") {
        limit_per_class = FlagNumber<std::size_t>(a, value());
      } else if (a == "--distance") {
        const std::string d = value();
        auto kind = ParseDistance(d);
        if (!kind) throw std::invalid_argument("unknown distance " + d);
        memory_settings.distance = *kind;
      } else if (a == "--neighbours") {
        const std::string k = value();
        neighbours = 0;
        if (k != "auto") {
          neighbours = FlagNumber<std::size_t>(a, k);
          if (neighbours == 0) return OpenEndedUsage("--neighbours must be positive (or auto)");
        }
      } else if (a == "--vote") {
        const std::string v = value();
        vote_auto = v == "auto";
        if (!vote_auto) {
          StatusOr<VoteRule> rule = ParseVoteRule(v);
          if (!rule.ok()) throw std::invalid_argument(rule.status().message());
          vote = *rule;
        }
      } else if (a == "--stored-frames") {
        const std::string f = value();
        frames_auto = f == "auto";
        if (!frames_auto) {
          const std::optional<StoredFrames> parsed = ParseStoredFrames(f);
          if (!parsed) return OpenEndedUsage("--stored-frames must be object, all-signs or auto");
          frames = *parsed;
        }
      } else if (a == "--unknown-distance") {
        const std::string d = value();
        if (d != "auto") unknown_distance = FlagNumber<float>(a, d);
      } else if (a == "--json") {
        json = true;
      } else if (a == "--trace-all") {
        trace_all = true;
      } else if (a == "--quiet") {
        quiet = true;
      } else if (a == "--help" || a == "-h") {
        std::cout << OpenEndedUsageText();
        return 0;
      } else if (!ParseEncoderFlag(a, value, settings)) {
        throw std::invalid_argument("unknown option " + a);
      }
    }
  } catch (const std::exception& e) {
    return OpenEndedUsage(e.what());
  }
  if (manifest_path.empty()) return OpenEndedUsage("--manifest is required");
  if (experiments == 0 || thresholds.empty() || encoders.empty()) {
    return OpenEndedUsage("experiments, thresholds and encoders must not be empty");
  }
  if (protocol.initial_instances == 0 || protocol.window_factor == 0) {
    return OpenEndedUsage("--initial-instances and --window-factor must be positive");
  }

  StatusOr<std::vector<ManifestEntry>> manifest = ReadManifest(manifest_path);
  if (!manifest.ok()) {
    std::cerr << "orthonet-eval: " << manifest.status().message() << "\n";
    return 1;
  }
  // The pool: every object that can be described (the same for every method and both agents).
  std::vector<ManifestEntry> usable;
  std::size_t skipped = 0;
  for (ManifestEntry& e : SelectEntries(*manifest, "", limit_per_class)) {
    StatusOr<PointCloud> cloud = LoadPcdFile(e.path);
    if (cloud.ok() && PrepareObject(std::move(cloud).value(), memory_settings.limits).ok()) {
      usable.push_back(std::move(e));
    } else {
      ++skipped;
    }
  }
  const InstancePool pool = MakePool(std::move(usable));
  if (!quiet) {
    std::cerr << "pool: " << pool.entries.size() << " objects in " << pool.by_category.size()
              << " categories (" << skipped << " skipped: not loadable or not describable)\n";
  }

  std::vector<Run> runs;
  auto run_all = [&](OpenEndedAgent& agent, Run base) -> Status {
    for (double tau : thresholds) {
      Run run = base;
      run.threshold = tau;
      ProtocolOptions p = protocol;
      p.threshold = tau;
      for (std::size_t e = 0; e < experiments; ++e) {
        ProgressFn progress;
        std::ostringstream label;
        label << "[" << run.method << " tau=" << tau << "] experiment " << e + 1 << "/"
              << experiments;
        if (!quiet) {
          progress = [&](const Iteration& it) {
            if (it.index % 25 == 0) {
              std::cerr << "\r" << label.str() << ": iteration " << it.index << ", " << it.learned
                        << " categories, protocol accuracy " << std::fixed << std::setprecision(2)
                        << it.protocol_accuracy << "   " << std::flush;
            }
          };
        }
        StatusOr<ExperimentResult> r = RunExperiment(pool, agent, p, e, progress);
        if (!r.ok()) return r.status();
        if (!quiet) {
          std::cerr << "\r" << label.str() << ": " << r->qci << " iterations, " << r->alc
                    << " categories, " << r->stop_reason << ", " << std::setprecision(1)
                    << r->seconds << " s            \n";
        }
        run.experiments.push_back(std::move(r).value());
      }
      runs.push_back(std::move(run));
    }
    return Status::Ok();
  };

  if (!target.empty()) {
    Client client(target, ClientOptions{.timeout = std::chrono::seconds(60),
                                        .client_name = "orthonet-eval open-ended"});
    auto info = client.GetMemoryInfo();
    if (!info.ok()) {
      std::cerr << "orthonet-eval: " << FromGrpc(info.status, "GetMemoryInfo " + target).message()
                << "\n";
      return 1;
    }
    const auto& m = info.response;
    Run base{"orthonetd " + MethodName(m.encoder()),
             "daemon " + target,
             m.encoder(),
             m.encoder_fingerprint(),
             m.distance(),
             m.unknown_distance(),
             m.neighbours(),
             0,
             {},
             m.vote_rule().empty() ? "majority" : m.vote_rule(),
             m.stored_frames().empty() ? "object" : m.stored_frames()};
    DaemonAgent agent(pool, client, erase);
    if (Status s = run_all(agent, base); !s.ok()) {
      std::cerr << "orthonet-eval: " << s.message() << "\n";
      return 1;
    }
  } else {
    for (const std::string& kind : encoders) {
      EncoderSettings es = settings;
      es.kind = kind;
      StatusOr<std::unique_ptr<Encoder>> encoder = MakeEncoder(es);
      if (!encoder.ok()) {
        std::cerr << "orthonet-eval: " << encoder.status().message() << "\n";
        return 1;
      }
      MemoryAgentSettings ms = memory_settings;
      ms.unknown_distance = unknown_distance.value_or((*encoder)->default_unknown_distance());
      const NeighbourRule rule = (*encoder)->default_neighbour_rule();
      ms.neighbours = neighbours > 0 ? neighbours : rule.neighbours;
      ms.vote = vote_auto ? rule.vote : vote;
      ms.frames = frames_auto ? (*encoder)->default_stored_frames() : frames;
      Run base{MethodName(kind),
               "in-process",
               kind,
               MemoryFingerprint((*encoder)->fingerprint(), ms.frames, ms.cleanup, FrameOptions{}),
               DistanceName(ms.distance),
               ms.unknown_distance,
               ms.neighbours,
               0,
               {},
               VoteRuleName(ms.vote),
               StoredFramesName(ms.frames)};
      MemoryAgent agent(pool, **encoder, ms);
      if (Status s = run_all(agent, base); !s.ok()) {
        std::cerr << "orthonet-eval: " << s.message() << "\n";
        return 1;
      }
    }
  }

  if (json) {
    nlohmann::json j;
    j["protocol"] = {{"initial_instances", protocol.initial_instances},
                     {"window_factor", protocol.window_factor},
                     {"give_up", protocol.give_up},
                     {"experiments", experiments},
                     {"seed", protocol.seed},
                     {"definitions", kProtocolDefinitions}};
    j["pool"] = {{"manifest", manifest_path},
                 {"objects", pool.entries.size()},
                 {"categories", pool.by_category.size()},
                 {"skipped", skipped}};
    for (const Run& r : runs) {
      nlohmann::json jr = {{"method", r.method},         {"agent", r.agent},
                           {"encoder", r.encoder},       {"fingerprint", r.fingerprint},
                           {"distance", r.distance},     {"unknown_distance", r.unknown_distance},
                           {"neighbours", r.neighbours}, {"vote", r.vote},
                           {"stored_frames", r.frames},  {"threshold", r.threshold}};
      for (const auto& [name, field] : kMetrics) {
        const Stat s = Summarise(r.experiments, field);
        jr["summary"][name] = {{"mean", s.mean}, {"std", s.std}};
      }
      std::map<std::string, int> reasons;
      for (std::size_t e = 0; e < r.experiments.size(); ++e) {
        ++reasons[r.experiments[e].stop_reason];
        jr["experiments"].push_back(ExperimentJson(r.experiments[e], trace_all || e == 0));
      }
      jr["stop_reasons"] = reasons;
      j["runs"].push_back(std::move(jr));
    }
    std::cout << j.dump(1) << "\n";
    return 0;
  }

  std::cout << "pool: " << pool.entries.size() << " objects, " << pool.by_category.size()
            << " categories, from " << manifest_path << "\nprotocol: " << experiments
            << " experiments (seeds " << protocol.seed << ".." << protocol.seed + experiments - 1
            << "), " << protocol.initial_instances << " instances per introduction, window "
            << protocol.window_factor << "n, give up after " << protocol.give_up
            << " iterations\n\n";
  for (const Run& r : runs) {
    std::cout << r.method << " (" << r.agent << ", " << r.fingerprint << ", " << r.distance;
    if (r.neighbours > 1) std::cout << ", " << r.vote << " of " << r.neighbours;
    if (r.frames != "object") std::cout << ", stored under " << r.frames;
    std::cout << ", unknown beyond " << r.unknown_distance << ", tau " << r.threshold << ")\n"
              << "  exp  seed    QCI  ALC    AIC    GCA    APA  seconds  stop\n";
    for (std::size_t e = 0; e < r.experiments.size(); ++e) {
      const ExperimentResult& x = r.experiments[e];
      std::cout << std::fixed << "  " << std::setw(3) << e + 1 << std::setw(6) << x.seed
                << std::setw(7) << x.qci << std::setw(5) << x.alc << std::setprecision(2)
                << std::setw(7) << x.aic << std::setw(7) << x.gca << std::setw(7) << x.apa
                << std::setprecision(1) << std::setw(9) << x.seconds << "  " << x.stop_reason
                << "\n";
    }
    std::cout << "  mean +- std:";
    for (const auto& [name, field] : kMetrics) {
      const Stat s = Summarise(r.experiments, field);
      std::cout << std::setprecision(name == "gca" || name == "apa" ? 3 : 2) << "  " << name << " "
                << s.mean << " +- " << s.std;
    }
    std::cout << "\n\n";
  }
  std::cout << kProtocolDefinitions << "\n";
  return 0;
}

}  // namespace orthonet
