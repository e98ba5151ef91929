#pragma once
// Private: the library's loops over the caller's ThreadPool. Work item i always runs the same computation
// whatever the thread count, so results that are written per item are deterministic.

#include <algorithm>
#include <thread>

#include "vhgrasp/core/thread_pool.hpp"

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

/// Runs fn(worker, i) for every i in [0, count) on pool (see ThreadPool::ParallelFor), or on the calling
/// thread, worker 0, in order, when there is none.
template <class Fn>
void ParallelFor(const ThreadPool* pool, long long count, Fn&& fn) {
  if (pool != nullptr) {
    pool->ParallelFor(count, fn);
    return;
  }
  for (long long i = 0; i < count; ++i) fn(0, i);
}

/// The workers a loop on pool may use: pool's threads, 1 without one (for per-worker scratch).
inline int Workers(const ThreadPool* pool) { return pool != nullptr ? pool->threads() : 1; }

}  // namespace vhgrasp::detail
