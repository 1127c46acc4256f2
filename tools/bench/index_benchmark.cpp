// Approximate nearest-view search at 100k-1M views against orthonet's exact chi-squared scan, on
// descriptors derived from real ones: hnswlib's HNSW graph (Debian libhnswlib-dev), and orthonet's
// own inverted file (core/cluster_index.h: k-means lists under chi2, the nearest `probe` lists
// scanned exactly).
//
// Chi-squared is not a metric hnswlib knows, but it is tied to the Hellinger distance: with
// h(p,q) = sum (sqrt p - sqrt q)^2, one has h <= 2 chi2 <= 2 h (per bin: (p-q)^2/(p+q) =
// (sqrt p - sqrt q)^2 (1 + 2 sqrt(pq)/(p+q))). So the index is built in L2 over sqrt(descriptor),
// asked for `candidates` neighbours, and those are re-ranked by the exact chi-squared.
//
// Data: the real pooled MobileNet-v2 descriptors of ModelNet10 (orthonet-eval offline
// --export-descriptors). A memory of N views repeats the 3,991 train descriptors, each copy but
// the first with multiplicative log-normal noise (sigma, per value; zeros stay zero), standing in
// for many views of the same objects; the queries are the 908 real test descriptors.
// Reported per ef: recall@1 (the re-ranked first answer has the exact nearest distance), within 1%
// (its distance is at most 1.01 x the exact nearest), category agreement with the exact 1-NN,
// the mean number of answers the index returned (fewer than asked: the reachable part of the
// graph is smaller; for the inverted file: the views scanned), and ms per query (all threads);
// plus build time, the exact scan's time, and how many views lie within 1% of each query's
// nearest distance (near-ties: noisy copies of one object crowd that shell).
//
// Run: orthonet-eval offline --manifest ../shared/datasets/modelnet10/manifest.csv --encoder cnn
//        --pooling max --export-descriptors /tmp/mn10.desc
//      orthonet_index_benchmark --descriptors /tmp/mn10.desc --views 100000
#include <hnswlib/hnswlib.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "eval_flags.h"
#include "orthonet/core/memory/cluster_index.h"
#include "orthonet/core/memory/descriptor_matrix.h"
#include "orthonet/core/memory/distance.h"

namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

struct Rows {
  std::size_t dim = 0;
  std::vector<float> values;  // row major
  std::vector<std::string> category;
  std::size_t size() const { return category.size(); }
  const float* row(std::size_t i) const { return values.data() + i * dim; }
};

bool ReadExport(const std::string& path, Rows& train, Rows& test) {
  std::ifstream in(path, std::ios::binary);
  std::string magic;
  if (!std::getline(in, magic) || magic != "orthonet-descriptors 1") return false;
  std::uint64_t count = 0;
  in.read(reinterpret_cast<char*>(&count), 8);
  for (std::uint64_t i = 0; i < count && in; ++i) {
    std::uint8_t split = 0;
    std::uint64_t n = 0, dim = 0;
    in.read(reinterpret_cast<char*>(&split), 1);
    in.read(reinterpret_cast<char*>(&n), 8);
    if (!in || n > 4096) return false;
    std::string category(n, '\0');
    in.read(category.data(), static_cast<std::streamsize>(n));
    in.read(reinterpret_cast<char*>(&dim), 8);
    if (!in || dim == 0 || dim > (1u << 16)) return false;
    Rows& into = split == 0 ? train : test;
    if (into.dim == 0) into.dim = dim;
    if (into.dim != dim) return false;
    const std::size_t at = into.values.size();
    into.values.resize(at + dim);
    in.read(reinterpret_cast<char*>(into.values.data() + at),
            static_cast<std::streamsize>(dim * 4));
    into.category.push_back(std::move(category));
  }
  return static_cast<bool>(in) && train.size() > 0 && test.size() > 0 && train.dim == test.dim;
}

std::vector<std::size_t> ParseList(const std::string& flag, const std::string& s) {
  std::vector<std::size_t> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    out.push_back(orthonet::FlagNumber<std::size_t>(flag, item));
  return out;
}

template <typename Fn>
void ParallelFor(std::size_t n, unsigned threads, Fn fn) {
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      for (std::size_t i = t; i < n; i += threads) fn(i);
    });
  }
  for (auto& th : pool) th.join();
}

// An index's answers against the exact ones, over all queries.
struct Tally {
  std::size_t hits = 0, close = 0, agree = 0, right = 0;
  void Count(float best, float exact_best, const std::string& answer,
             const std::string& exact_answer, const std::string& truth) {
    hits += best <= exact_best;
    close += best <= 1.01f * exact_best;
    agree += answer == exact_answer;
    right += answer == truth;
  }
  // recall@1, within 1%, same category as the exact answer, accuracy, ms per query.
  void Print(double n, double ms) const {
    std::cout << std::setprecision(4) << std::setw(10) << static_cast<double>(hits) / n
              << std::setw(11) << static_cast<double>(close) / n << std::setw(15)
              << static_cast<double>(agree) / n << std::setw(10) << static_cast<double>(right) / n
              << std::setprecision(2) << std::setw(10) << ms << "\n";
  }
};

int Usage(const char* why) {
  std::cerr << "orthonet_index_benchmark: " << why << R"(
usage: orthonet_index_benchmark --descriptors FILE [options]
  --views N          views in the memory (default 100000)
  --sigma S          log-normal noise of the copies (default 0.25)
  --m M              HNSW links per node (default 16)
  --ef-construction E (default 100)
  --ef LIST          search breadths to try (default 16,32,64,128,256)
  --candidates K     neighbours taken from the index and re-ranked by chi2 (default: ef)
  --index LIST       which indexes: hnsw, ivf or hnsw,ivf (default)
  --lists N          inverted-file lists (default 1024)
  --probe LIST       lists scanned per query (default 1,2,4,8,16,32)
  --threads T        build and exact-scan threads (default: hardware threads)
)";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string path;
  std::size_t views = 100000, m = 16, ef_construction = 100, candidates = 0;
  double sigma = 0.25;
  std::vector<std::size_t> efs = {16, 32, 64, 128, 256};
  std::vector<std::size_t> probes = {1, 2, 4, 8, 16, 32};
  std::size_t lists = 1024;
  bool run_hnsw = true, run_ivf = true;
  unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      if (a == "--descriptors")
        path = value();
      else if (a == "--views")
        views = orthonet::FlagNumber<std::size_t>(a, value());
      else if (a == "--sigma")
        sigma = orthonet::FlagNumber<double>(a, value());
      else if (a == "--m")
        m = orthonet::FlagNumber<std::size_t>(a, value());
      else if (a == "--ef-construction")
        ef_construction = orthonet::FlagNumber<std::size_t>(a, value());
      else if (a == "--ef")
        efs = ParseList(a, value());
      else if (a == "--candidates")
        candidates = orthonet::FlagNumber<std::size_t>(a, value());
      else if (a == "--index") {
        const std::string v = value();
        run_hnsw = v.find("hnsw") != std::string::npos;
        run_ivf = v.find("ivf") != std::string::npos;
        if (!run_hnsw && !run_ivf) throw std::invalid_argument("--index: hnsw and/or ivf");
      } else if (a == "--lists")
        lists = orthonet::FlagNumber<std::size_t>(a, value());
      else if (a == "--probe")
        probes = ParseList(a, value());
      else if (a == "--threads")
        threads =
            std::max(1u, static_cast<unsigned>(orthonet::FlagNumber<std::size_t>(a, value())));
      else if (a == "--help")
        return Usage("help") - 2;
      else
        throw std::invalid_argument("unknown option " + a);
    }
  } catch (const std::exception& e) {
    return Usage(e.what());
  }
  if (path.empty()) return Usage("--descriptors is required");
  Rows train, test;
  if (!ReadExport(path, train, test)) return Usage(("cannot read " + path).c_str());
  const std::size_t dim = train.dim;

  // The memory: copies of the train descriptors; copy 0 of each is the real one. Held the way
  // orthonetd holds it (a float32 DescriptorMatrix), made in blocks of rows on all threads.
  orthonet::DescriptorMatrix memory(dim, orthonet::DescriptorPrecision::kFloat32);
  memory.Reserve(views);
  std::vector<std::string> memory_category(views);
  constexpr std::size_t kBlock = 8192;
  for (std::size_t block = 0; block * kBlock < views; ++block) {
    const std::size_t first = block * kBlock, count = std::min(kBlock, views - first);
    std::vector<float> rows(count * dim);
    ParallelFor(threads, threads, [&](std::size_t t) {
      std::mt19937 rng(static_cast<unsigned>(17 + block * threads + t));
      std::normal_distribution<float> noise(0.0f, static_cast<float>(sigma));
      for (std::size_t r = t; r < count; r += threads) {
        const std::size_t v = first + r, source = v % train.size();
        const float* src = train.row(source);
        for (std::size_t i = 0; i < dim; ++i) {
          rows[r * dim + i] = v < train.size() ? src[i] : src[i] * std::exp(noise(rng));
        }
      }
    });
    for (std::size_t r = 0; r < count; ++r) {
      memory.Append(std::span<const float>(rows.data() + r * dim, dim));
      memory_category[first + r] = train.category[(first + r) % train.size()];
    }
  }
  const auto chi2 = orthonet::DistanceKind::kChiSquared;
  auto distance_to = [&](const float* query, std::size_t v) {
    float d = 0;
    memory.Distances(chi2, std::span<const float>(query, dim), v, v + 1, &d);
    return d;
  };

  // Exact answers: the chi-squared scan orthonet runs, split over the threads. Also counted (not
  // timed): the views within 1% of the nearest distance, i.e. how many near-ties an index must
  // tell apart to return the very nearest view.
  std::vector<float> exact_d(test.size());
  std::vector<std::size_t> exact_id(test.size());
  std::vector<std::size_t> near_ties(test.size());
  std::vector<float> all(views);
  double exact_total_ms = 0;
  for (std::size_t q = 0; q < test.size(); ++q) {
    std::vector<float> best(threads, INFINITY);
    std::vector<std::size_t> arg(threads, 0);
    const auto t0 = Clock::now();
    ParallelFor(threads, threads, [&](std::size_t t) {
      const std::size_t begin = views * t / threads, end = views * (t + 1) / threads;
      memory.Distances(chi2, std::span<const float>(test.row(q), dim), begin, end,
                       all.data() + begin);
      for (std::size_t v = begin; v < end; ++v) {
        if (all[v] < best[t]) best[t] = all[v], arg[t] = v;
      }
    });
    const auto w =
        static_cast<std::size_t>(std::min_element(best.begin(), best.end()) - best.begin());
    exact_d[q] = best[w];
    exact_id[q] = arg[w];
    exact_total_ms += Ms(Clock::now() - t0);
    near_ties[q] = static_cast<std::size_t>(
        std::count_if(all.begin(), all.end(), [&](float d) { return d <= 1.01f * exact_d[q]; }));
  }
  const double exact_ms = exact_total_ms / static_cast<double>(test.size());
  std::vector<std::size_t> ties_sorted = near_ties;
  std::sort(ties_sorted.begin(), ties_sorted.end());
  std::size_t exact_right = 0;
  for (std::size_t q = 0; q < test.size(); ++q) {
    exact_right += memory_category[exact_id[q]] == test.category[q];
  }

  std::cout << std::fixed;
  std::cout << "memory " << views << " views x " << dim << " (" << train.size()
            << " real train descriptors, copies with log-normal noise sigma " << sigma << "), "
            << test.size() << " real test queries, " << threads << " threads\n";
  std::cout << "exact chi2 scan: " << std::setprecision(2) << exact_ms
            << " ms/query, category accuracy " << std::setprecision(4)
            << static_cast<double>(exact_right) / static_cast<double>(test.size()) << "\n";
  std::cout << "views within 1% of the nearest distance, per query: median "
            << ties_sorted[ties_sorted.size() / 2] << ", 90th percentile "
            << ties_sorted[ties_sorted.size() * 9 / 10] << ", max " << ties_sorted.back() << "\n";
  if (run_hnsw) {
    // The HNSW index, over sqrt(descriptor) in L2.
    hnswlib::L2Space space(dim);
    auto t0 = Clock::now();
    hnswlib::HierarchicalNSW<float> index(&space, views, m, ef_construction, 100);
    ParallelFor(views, threads, [&](std::size_t v) {
      std::vector<float> root(dim);
      const std::vector<float> row = memory.Row(v);
      for (std::size_t i = 0; i < dim; ++i) root[i] = std::sqrt(std::max(0.0f, row[i]));
      index.addPoint(root.data(), v, /*replace_deleted=*/false);
    });
    const double build_s = Ms(Clock::now() - t0) / 1000.0;

    std::cout << "HNSW (L2 over sqrt, M " << m << ", ef_construction " << ef_construction
              << ") built in " << std::setprecision(1) << build_s << " s\n";
    std::cout
        << "   ef  candidates  returned  recall@1  within-1%  same-category  accuracy  ms/query "
           "(index + re-rank)\n";
    for (std::size_t ef : efs) {
      index.setEf(ef);
      const std::size_t k = candidates ? candidates : ef;
      Tally tally;
      std::size_t returned = 0;
      t0 = Clock::now();
      for (std::size_t q = 0; q < test.size(); ++q) {
        std::vector<float> root(dim);
        for (std::size_t i = 0; i < dim; ++i) root[i] = std::sqrt(std::max(0.0f, test.row(q)[i]));
        auto found = index.searchKnn(root.data(), k);
        // Fewer than k answers: the part of the graph the search can reach holds fewer than k
        // views.
        returned += found.size();
        float best = INFINITY;
        std::size_t arg = 0;
        for (; !found.empty(); found.pop()) {
          const std::size_t v = found.top().second;
          const float d = distance_to(test.row(q), v);
          if (d < best) best = d, arg = v;
        }
        tally.Count(best, exact_d[q], memory_category[arg], memory_category[exact_id[q]],
                    test.category[q]);
      }
      const double n = static_cast<double>(test.size());
      std::cout << std::setw(5) << ef << std::setw(12) << k << std::setprecision(1) << std::setw(10)
                << static_cast<double>(returned) / n;
      tally.Print(n, Ms(Clock::now() - t0) / n);
    }
  }
  if (run_ivf) {
    orthonet::ClusterIndex ivf(dim, chi2);
    auto t0 = Clock::now();
    ivf.Build(memory, orthonet::ClusterIndexOptions{.lists = lists, .threads = threads});
    const double build_s = Ms(Clock::now() - t0) / 1000.0;
    std::cout << std::setprecision(1) << "inverted file (k-means under chi2, " << ivf.lists()
              << " lists of " << ivf.smallest_list() << " to " << ivf.largest_list()
              << " views) built in " << build_s << " s\n";
    std::cout << "probe   scanned  recall@1  within-1%  same-category  accuracy  ms/query "
                 "(centroids + exact scan of the lists, threads as above)\n";
    for (std::size_t probe : probes) {
      Tally tally;
      std::size_t scanned = 0;
      t0 = Clock::now();
      for (std::size_t q = 0; q < test.size(); ++q) {
        const std::span<const float> query(test.row(q), dim);
        std::size_t compared = 0;
        const std::vector<orthonet::IndexHit> found =
            ivf.Search(query, probe, 1, &compared, threads);
        scanned += compared;
        const float best = found.empty() ? INFINITY : found[0].distance;
        const std::size_t arg = found.empty() ? 0 : found[0].row;
        tally.Count(best, exact_d[q], memory_category[arg], memory_category[exact_id[q]],
                    test.category[q]);
      }
      const double n = static_cast<double>(test.size());
      std::cout << std::setw(5) << probe << std::setprecision(0) << std::setw(10)
                << static_cast<double>(scanned) / n;
      tally.Print(n, Ms(Clock::now() - t0) / n);
    }
  }
  return 0;
}
