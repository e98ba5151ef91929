#pragma once
// Private: the one worker pool of the library. Work item i always runs the same computation whatever the
// thread count, so results that are written per item are deterministic.

#include <algorithm>
#include <exception>
#include <thread>
#include <vector>

#if defined(__linux__)
#include <sched.h>
#endif

namespace vhgrasp::detail {

/// The CPUs this process may run on (its affinity mask: what taskset, cpusets and cluster schedulers leave
/// it), else the hardware concurrency; at least 1. Read once per process.
inline int AvailableCpus() {
  static const int cpus = [] {
#if defined(__linux__)
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0) return CPU_COUNT(&set);
#endif
    return static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  }();
  return cpus;
}

/// Workers to use: `threads` (0 or less: every CPU this process may run on), at most `items`, at least 1.
inline int ResolveThreads(int threads, long long items) {
  const int wanted = threads > 0 ? threads : AvailableCpus();
  return static_cast<int>(std::max<long long>(1, std::min<long long>(wanted, items)));
}

/// Runs fn(worker, i) for every i in [0, count), worker t taking i = t, t + workers, ... The first exception
/// (of the lowest worker) is rethrown after every worker has stopped. One worker runs on the calling thread.
template <class Fn>
void ParallelFor(long long count, int threads, Fn&& fn) {
  if (count <= 0) return;
  const int workers = ResolveThreads(threads, count);
  if (workers == 1) {  // no threads, and nothing allocated
    for (long long i = 0; i < count; ++i) fn(0, i);
    return;
  }
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(workers));
  const auto work = [&](int t) {
    try {
      for (long long i = t; i < count; i += workers) fn(t, i);
    } catch (...) {
      errors[static_cast<std::size_t>(t)] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(workers - 1));
  for (int t = 1; t < workers; ++t) pool.emplace_back(work, t);
  work(0);
  for (auto& th : pool) th.join();
  for (const auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace vhgrasp::detail
