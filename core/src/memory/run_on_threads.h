// RunOnThreads: the fan-out of core's parallel loops (the exact scan, the cluster index's build
// and search). Private to core/src.
#pragma once

#include <cstddef>
#include <system_error>
#include <thread>
#include <vector>

namespace orthonet {

// Calls fn(t) for every t in [0, threads): t = 0 on the caller's thread, the others on threads of
// their own, and returns when all are done. A thread that cannot be had (process limit) runs its
// part on the caller's thread instead: the same result, only later.
template <typename Fn>
void RunOnThreads(std::size_t threads, Fn&& fn) {
  std::vector<std::jthread> helpers;
  if (threads > 1) helpers.reserve(threads - 1);
  for (std::size_t t = 1; t < threads; ++t) {
    try {
      helpers.emplace_back([&fn, t] { fn(t); });
    } catch (const std::system_error&) {
      fn(t);
    }
  }
  fn(std::size_t{0});
}  // the jthreads join here

}  // namespace orthonet
