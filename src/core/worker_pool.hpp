#pragma once
// Private: a small pool of threads that stay alive between parallel loops, for code that runs many short
// loops in a row (a network forward pass of one sample is a handful of 0.05–0.5 ms layers). The schedule is
// ParallelFor's — worker t takes i = t, t + workers, ... — so results are the same as with ParallelFor and
// any thread count. Owned by one caller at a time (a per-thread workspace); not for nested use from inside
// its own loop.
//
// Waiting spins before it sleeps. Waking a sleeping thread through the kernel cost 20–50 µs on the
// development VM (the futex call and the other virtual CPU's wake-up), as much as the work of a layer split
// over two threads; so an idle worker watches for the next loop for kSpin before it sleeps, and the caller
// watches for the workers to finish likewise. A worker therefore keeps its core busy for up to kSpin after
// each loop. A pool with more workers than the CPUs the process may run on does not spin: spinning threads
// would keep the others off the CPUs (one sample on 3 workers over 2 CPUs ran 3.6× slower than on 2).

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

#include "core/parallel.hpp"

namespace vhgrasp::detail {

class WorkerPool {
 public:
  /// How long a waiting thread spins before it sleeps.
  static constexpr std::chrono::microseconds kSpin{200};

  /// A pool of `workers` workers: the calling thread and workers − 1 threads.
  explicit WorkerPool(int workers)
      : spin_(workers <= AvailableCpus()), errors_(static_cast<std::size_t>(std::max(1, workers))) {
    for (int t = 1; t < workers; ++t) threads_.emplace_back([this, t] { Loop(t); });
  }
  ~WorkerPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
      generation_.fetch_add(1, std::memory_order_release);
    }
    wake_.notify_all();
    for (auto& th : threads_) th.join();
  }
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int workers() const { return static_cast<int>(threads_.size()) + 1; }

  /// Runs fn(worker, i) for every i in [0, count) on min(use, workers(), count) workers; rethrows the first
  /// exception (of the lowest worker) after all have stopped.
  template <class Fn>
  void Run(long long count, int use, Fn&& fn) {
    if (count <= 0) return;
    const int w = static_cast<int>(std::max<long long>(1, std::min<long long>({use, workers(), count})));
    // The job as a plain function pointer and context (no std::function: it would allocate per loop).
    struct Job {
      std::remove_reference_t<Fn>* fn;
      long long count;
      int w;
    } job{&fn, count, w};
    const auto run = [](void* context, int t) {
      const Job& j = *static_cast<Job*>(context);
      for (long long i = t; i < j.count; i += j.w) (*j.fn)(t, i);
    };
    for (auto& e : errors_) e = nullptr;
    run_ = run;
    context_ = &job;
    use_ = w;
    // Every worker answers every loop, those beyond w without running it: so none is still reading this
    // loop's fields when the next one writes them.
    pending_.store(workers() - 1, std::memory_order_relaxed);
    bool wake = false;
    {
      // Under the lock, so that a worker going to sleep either sees the new generation or is counted.
      std::lock_guard<std::mutex> lock(mutex_);
      generation_.fetch_add(1, std::memory_order_release);
      wake = sleeping_ > 0;
    }
    if (wake) wake_.notify_all();
    try {
      run(&job, 0);
    } catch (...) {
      errors_[0] = std::current_exception();
    }
    if (!SpinUntil([this] { return pending_.load(std::memory_order_acquire) == 0; })) {
      std::unique_lock<std::mutex> lock(mutex_);
      done_.wait(lock, [this] { return pending_.load(std::memory_order_acquire) == 0; });
    }
    for (const auto& e : errors_) {
      if (e) std::rethrow_exception(e);
    }
  }

 private:
  /// Spins until ready() or kSpin has passed (not at all when the pool does not spin); whether ready() held.
  template <class Ready>
  bool SpinUntil(Ready&& ready) const {
    if (!spin_) return ready();
    const auto until = std::chrono::steady_clock::now() + kSpin;
    for (;;) {
      for (int i = 0; i < 64; ++i) {
        if (ready()) return true;
#if defined(__x86_64__) || defined(__i386__)
        __builtin_ia32_pause();
#endif
      }
      if (std::chrono::steady_clock::now() >= until) return ready();
    }
  }

  void Loop(int t) {
    long long seen = 0;
    for (;;) {
      const auto changed = [&] { return generation_.load(std::memory_order_acquire) != seen; };
      if (!SpinUntil(changed)) {
        std::unique_lock<std::mutex> lock(mutex_);
        ++sleeping_;
        wake_.wait(lock, changed);
        --sleeping_;
      }
      seen = generation_.load(std::memory_order_acquire);
      if (stop_) return;  // written before the generation that announced it
      if (t < use_) {
        try {
          run_(context_, t);
        } catch (...) {
          errors_[static_cast<std::size_t>(t)] = std::current_exception();
        }
      }
      if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
        // The caller may be asleep on done_: take the lock so that the notification cannot fall between its
        // check and its wait.
        std::lock_guard<std::mutex> lock(mutex_);
        done_.notify_one();
      }
    }
  }

  const bool spin_;  ///< whether waiting spins before it sleeps (not when workers outnumber the CPUs)
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::vector<std::thread> threads_;
  // The current loop, written by the caller before it publishes a new generation_ (release) and read by the
  // workers after they see it (acquire).
  void (*run_)(void*, int) = nullptr;
  void* context_ = nullptr;
  int use_ = 0;
  bool stop_ = false;
  std::atomic<long long> generation_{0};
  std::atomic<int> pending_{0};
  int sleeping_ = 0;  ///< workers asleep on wake_ (under mutex_)
  std::vector<std::exception_ptr> errors_;
};

}  // namespace vhgrasp::detail
