#include "core/worker_pool.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

namespace vhgrasp::detail {
namespace {

/// 2000 loops of varying size and use on `pool`: every item runs once, on one of the min(use, workers,
/// count) workers the loop may use.
void ExpectEveryItemOnceOnAWorkerItMayUse(WorkerPool& pool) {
  for (int round = 0; round < 2000; ++round) {
    const long long count = 1 + round % 17;
    const int use = 1 + round % (pool.workers() + 1);  // sometimes more than the pool has
    const int w = static_cast<int>(std::min<long long>({use, pool.workers(), count}));
    std::vector<int> worker_of(static_cast<std::size_t>(count), -1);
    std::vector<int> runs(static_cast<std::size_t>(count), 0);
    pool.Run(count, use, [&](int worker, long long i) {
      worker_of[static_cast<std::size_t>(i)] = worker;
      ++runs[static_cast<std::size_t>(i)];
    });
    for (long long i = 0; i < count; ++i) {
      ASSERT_EQ(runs[static_cast<std::size_t>(i)], 1) << "round " << round << " item " << i;
      ASSERT_GE(worker_of[static_cast<std::size_t>(i)], 0) << "round " << round;
      ASSERT_LT(worker_of[static_cast<std::size_t>(i)], w) << "round " << round;
    }
  }
}

TEST(WorkerPool, RunsEveryItemOnceOnAWorkerItMayUse) {
  // Three workers (spinning where the process has three CPUs or more), and one worker more than the CPUs
  // (never spinning).
  for (const int workers : {3, AvailableCpus() + 1}) {
    WorkerPool pool(workers);
    EXPECT_EQ(pool.workers(), workers);
    ExpectEveryItemOnceOnAWorkerItMayUse(pool);
  }
}

TEST(WorkerPool, WakesSleepingWorkersAndRethrowsTheLowestItemsError) {
  WorkerPool pool(2);
  std::atomic<long long> sum{0};
  for (int round = 0; round < 5; ++round) {
    // Longer than the spin: the worker has gone to sleep and must be woken.
    std::this_thread::sleep_for(WorkerPool::kSpin * 3);
    pool.Run(100, 2, [&](int, long long i) { sum += i; });
  }
  EXPECT_EQ(sum.load(), 5 * 4950);
  for (int round = 0; round < 20; ++round) {
    try {
      pool.Run(10, 2, [](int, long long i) {
        if (i % 4 == 1) throw std::runtime_error("item " + std::to_string(i));
      });
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "item 1");
    }
  }
  pool.Run(4, 2, [&](int, long long i) { sum += i; });  // still usable
  EXPECT_EQ(sum.load(), 5 * 4950 + 6);
}

}  // namespace
}  // namespace vhgrasp::detail
