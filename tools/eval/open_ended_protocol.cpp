#include "open_ended_protocol.h"

#include <algorithm>
#include <chrono>
#include <deque>
#include <random>
#include <set>

#include "orthonet/core/status_macros.h"

namespace orthonet {

const char* const kProtocolDefinitions = R"(Protocol (paper V-C), per experiment:
  - the agent starts empty; the teacher shuffles the category order and each category's
    instance order with the experiment's seed (seed + experiment index);
  - teach: a new category is introduced with the first `initial` instances of its order;
  - ask: the learned categories are asked in turn (round-robin, in order of introduction), each
    with its next never-seen instance; a wrong answer (or "unknown") is followed by a Correct
    with the true category, which stores that instance;
  - protocol accuracy: the share of correct answers over the iterations since the last
    introduction, all of them while there are fewer than window x n (n = learned categories),
    else the last window x n;
  - a new category is introduced when every learned category has been asked since the last
    introduction (or has no unseen instance left) and the protocol accuracy is above tau;
  - stop "cannot learn more": give_up iterations pass after the window first fills without that;
    stop "lack of data": no category left to introduce, or no unseen instance left to ask.
Metrics: QCI = question/correction iterations; ALC = categories introduced; AIC = stored
instances per learned category (initial + corrected), averaged over the learned categories;
GCA = correct answers / QCI over the whole run; APA = mean of the protocol accuracy over the
windows the teacher evaluated, i.e. over the iterations at which every learned category had been
asked since the last introduction (before that the teacher does not judge the agent).
Mean and std are over experiments (std: population, divides by the count).)";

InstancePool MakePool(std::vector<ManifestEntry> entries) {
  InstancePool pool;
  pool.entries = std::move(entries);
  for (std::size_t i = 0; i < pool.entries.size(); ++i) {
    pool.by_category[pool.entries[i].category].push_back(i);
  }
  return pool;
}

void SeededShuffle(std::vector<std::size_t>& v, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  for (std::size_t i = v.size(); i > 1; --i) {
    // Unbiased draw in [0, i) by rejection (the distribution classes are implementation defined).
    const std::uint64_t limit = std::mt19937_64::max() - std::mt19937_64::max() % i;
    std::uint64_t r;
    do r = rng();
    while (r >= limit);
    std::swap(v[i - 1], v[r % i]);
  }
}

namespace {

// Seed of one category's instance order, derived from the experiment seed.
std::uint64_t CategorySeed(std::uint64_t seed, std::size_t category) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (category + 1);  // splitmix64
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace

StatusOr<ExperimentResult> RunExperiment(const InstancePool& pool, OpenEndedAgent& agent,
                                         const ProtocolOptions& options, std::size_t experiment,
                                         const ProgressFn& progress) {
  if (options.initial_instances == 0 || options.window_factor == 0) {
    return InvalidArgument("initial instances and window factor must be positive");
  }
  const auto start = std::chrono::steady_clock::now();
  ExperimentResult result;
  result.seed = options.seed + experiment;
  ORTHONET_RETURN_IF_ERROR(agent.Reset());

  // Orders.
  std::vector<std::string> names;
  for (const auto& [name, items] : pool.by_category) names.push_back(name);
  std::vector<std::size_t> category_order(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) category_order[i] = i;
  SeededShuffle(category_order, result.seed);
  std::vector<std::vector<std::size_t>> instances(names.size());
  for (std::size_t c = 0; c < names.size(); ++c) {
    instances[c] = pool.by_category.at(names[c]);
    SeededShuffle(instances[c], CategorySeed(result.seed, c));
  }

  std::vector<std::size_t> learned;                  // category indices, in introduction order
  std::vector<std::size_t> cursor(names.size(), 0);  // next unseen instance per category
  std::vector<std::size_t> stored(names.size(), 0);
  std::size_t next_category = 0;
  std::deque<bool> since_intro;  // answers since the last introduction
  std::set<std::size_t> asked;   // categories asked since the last introduction
  std::size_t correct_total = 0;
  double protocol_sum = 0;
  std::size_t evaluated = 0;

  auto introduce = [&]() -> StatusOr<bool> {
    while (next_category < category_order.size()) {
      const std::size_t c = category_order[next_category++];
      // A category needs its teaching instances plus at least one to ask.
      if (instances[c].size() <= options.initial_instances) continue;
      std::span<const std::size_t> teach(instances[c].data(), options.initial_instances);
      ORTHONET_RETURN_IF_ERROR(agent.Teach(names[c], teach));
      cursor[c] = options.initial_instances;
      stored[c] = options.initial_instances;
      learned.push_back(c);
      since_intro.clear();
      asked.clear();
      result.introductions.push_back({result.qci, names[c]});
      return true;
    }
    return false;
  };

  StatusOr<bool> first = introduce();
  if (!first.ok()) return first.status();
  if (!*first) result.stop_reason = "lack of data (no category to introduce)";
  std::size_t turn = 0;  // round-robin position in `learned`
  while (result.stop_reason.empty()) {
    // Next learned category (in turn) that still has an unseen instance.
    std::size_t c = names.size();
    for (std::size_t k = 0; k < learned.size(); ++k) {
      const std::size_t candidate = learned[(turn + k) % learned.size()];
      if (cursor[candidate] < instances[candidate].size()) {
        c = candidate;
        turn = (turn + k + 1) % learned.size();
        break;
      }
    }
    if (c == names.size()) {
      result.stop_reason = "lack of data (no unseen instance left)";
      break;
    }
    const std::size_t object = instances[c][cursor[c]++];
    StatusOr<std::string> answer = agent.Recognize(object);
    if (!answer.ok()) {
      return Status(answer.status().code(),
                    pool.entries[object].path + ": " + answer.status().message());
    }
    const bool correct = *answer == names[c];
    if (!correct) {
      ORTHONET_RETURN_IF_ERROR(agent.Correct(names[c], object));
      ++stored[c];
    }
    ++result.qci;
    correct_total += correct;
    since_intro.push_back(correct);
    asked.insert(c);

    const std::size_t window = options.window_factor * learned.size();
    const std::size_t from = since_intro.size() > window ? since_intro.size() - window : 0;
    const auto hits = std::count(since_intro.begin() + static_cast<std::ptrdiff_t>(from),
                                 since_intro.end(), true);
    const double protocol =
        static_cast<double>(hits) / static_cast<double>(since_intro.size() - from);
    const bool all_asked = std::all_of(learned.begin(), learned.end(), [&](std::size_t l) {
      return asked.count(l) > 0 || cursor[l] == instances[l].size();
    });
    if (all_asked) {
      protocol_sum += protocol;
      ++evaluated;
    }
    Iteration it{
        result.qci,     names[c],
        *answer,        correct,
        protocol,       static_cast<double>(correct_total) / static_cast<double>(result.qci),
        learned.size(), all_asked};
    if (progress) progress(it);
    result.trace.push_back(std::move(it));

    if (all_asked && protocol > options.threshold) {
      StatusOr<bool> more = introduce();
      if (!more.ok()) return more.status();
      if (!*more) result.stop_reason = "lack of data (all categories learned)";
    } else if (since_intro.size() >= window + options.give_up) {
      result.stop_reason = "cannot learn more";
    }
  }

  result.alc = learned.size();
  for (std::size_t c : learned) result.instances[names[c]] = stored[c];
  std::size_t stored_total = 0;
  for (std::size_t c : learned) stored_total += stored[c];
  result.aic = learned.empty() ? 0 : static_cast<double>(stored_total) / learned.size();
  result.gca = result.qci ? static_cast<double>(correct_total) / result.qci : 0;
  result.apa = evaluated ? protocol_sum / static_cast<double>(evaluated) : 0;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace orthonet
