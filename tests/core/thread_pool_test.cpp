#include "vhgrasp/core/thread_pool.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/parallel.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp {
namespace {

using testing::ExpectThrowWith;

TEST(ThreadPool, RunsEveryItemOnceAndAFreeWorkerTakesTheNextItem) {
  for (const int threads : {1, 2, 3}) {
    const ThreadPool pool(threads);
    EXPECT_EQ(pool.threads(), threads);
    for (const long long count : {1LL, 2LL, 7LL, 100LL}) {
      const int w = static_cast<int>(std::min<long long>(threads, count));
      std::vector<int> worker_of(static_cast<std::size_t>(count), -1);
      std::vector<int> runs(static_cast<std::size_t>(count), 0);
      pool.ParallelFor(count, [&](int worker, long long i) {
        worker_of[static_cast<std::size_t>(i)] = worker;
        ++runs[static_cast<std::size_t>(i)];
      });
      for (long long i = 0; i < count; ++i) {
        ASSERT_EQ(runs[static_cast<std::size_t>(i)], 1) << threads << " threads, item " << i;
        ASSERT_GE(worker_of[static_cast<std::size_t>(i)], 0);
        ASSERT_LT(worker_of[static_cast<std::size_t>(i)], w) << threads << " threads";
      }
    }
  }
  // Items of very different cost: item 0 takes 200 ms, the other 20 take 2 ms each. A fixed interleaved
  // schedule would leave worker 0 with items 0, 2, ..., 20 (220 ms) while worker 1 idles after 20 ms; taken
  // as workers come free, worker 1 runs all the short items while worker 0 is on the long one.
  {
    const ThreadPool pool(2);
    std::vector<int> worker_of(21, -1);
    pool.ParallelFor(21, [&](int worker, long long i) {
      worker_of[static_cast<std::size_t>(i)] = worker;
      std::this_thread::sleep_for(std::chrono::milliseconds(i == 0 ? 200 : 2));
    });
    int beside_the_long_one = 0;
    for (std::size_t i = 1; i < worker_of.size(); ++i) beside_the_long_one += worker_of[i] != worker_of[0];
    EXPECT_GE(beside_the_long_one, 15);  // 20 when nothing else runs; a loaded CI machine may delay worker 1
  }
  EXPECT_EQ(ThreadPool(0).threads(), detail::AvailableCpus());
  ExpectThrowWith<InvalidArgument>([] { ThreadPool(-1); }, {"threads = -1", "0 (every CPU"});
  ExpectThrowWith<InvalidArgument>([] { ThreadPool(1025); }, {"threads = 1025"});
}

TEST(ThreadPool, ALoopStartedInsideOneOfItsLoopsRunsOnThatWorkerAlone) {
  // The evaluation's shape: an outer loop over trials, each trial's stages looping on the same pool.
  const ThreadPool pool(2);
  std::mutex mutex;
  std::vector<std::pair<std::thread::id, std::thread::id>> outer_inner;
  std::vector<int> inner_workers;
  std::atomic<int> inner_items{0};
  pool.ParallelFor(4, [&](int, long long) {
    const std::thread::id outer = std::this_thread::get_id();
    // Long enough that the other worker, woken for the loop, takes one of the four.
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    pool.ParallelFor(10, [&](int worker, long long) {
      ++inner_items;
      std::lock_guard<std::mutex> lock(mutex);
      outer_inner.emplace_back(outer, std::this_thread::get_id());
      inner_workers.push_back(worker);
    });
  });
  EXPECT_EQ(inner_items.load(), 40);
  std::set<std::thread::id> outer_threads;
  for (const auto& [outer, inner] : outer_inner) {
    EXPECT_EQ(outer, inner);
    outer_threads.insert(outer);
  }
  EXPECT_EQ(outer_threads.size(), 2u);  // the outer loop did use both workers
  for (const int w : inner_workers) EXPECT_EQ(w, 0);
  // After the loop the pool is free again: a loop spreads over both workers.
  std::set<std::thread::id> after;
  pool.ParallelFor(2, [&](int, long long) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    std::lock_guard<std::mutex> lock(mutex);
    after.insert(std::this_thread::get_id());
  });
  EXPECT_EQ(after.size(), 2u);
}

TEST(ThreadPool, CallersOnOtherThreadsShareItAndEveryItemStillRunsOnce) {
  const ThreadPool pool(2);
  constexpr int kCallers = 3, kRounds = 200, kItems = 9;
  std::vector<std::vector<int>> runs(kCallers, std::vector<int>(kRounds * kItems, 0));
  std::vector<std::thread> callers;
  for (int c = 0; c < kCallers; ++c) {
    callers.emplace_back([&, c] {
      for (int round = 0; round < kRounds; ++round) {
        pool.ParallelFor(kItems, [&](int, long long i) { ++runs[c][round * kItems + static_cast<int>(i)]; });
      }
    });
  }
  for (auto& t : callers) t.join();
  for (int c = 0; c < kCallers; ++c) {
    for (int k = 0; k < kRounds * kItems; ++k) ASSERT_EQ(runs[c][k], 1) << "caller " << c << ", item " << k;
  }
}

TEST(ThreadPool, RethrowsTheLowestItemsErrorAndStaysUsable) {
  const ThreadPool pool(2);
  for (int round = 0; round < 20; ++round) {
    try {
      pool.ParallelFor(10, [](int, long long i) {
        if (i >= 3) throw std::runtime_error("item " + std::to_string(i));
      });
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "item 3");  // whichever worker ran it, and whatever else threw
    }
  }
  std::atomic<long long> sum{0};
  pool.ParallelFor(100, [&](int, long long i) { sum += i; });
  EXPECT_EQ(sum.load(), 4950);
  // Without a pool the library's loops run on the calling thread, in order.
  std::vector<long long> order;
  detail::ParallelFor(nullptr, 5, [&](int worker, long long i) {
    EXPECT_EQ(worker, 0);
    order.push_back(i);
  });
  EXPECT_EQ(order, (std::vector<long long>{0, 1, 2, 3, 4}));
}

}  // namespace
}  // namespace vhgrasp
