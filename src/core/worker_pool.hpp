#pragma once
// Private: a small pool of threads that stay alive between parallel loops, for code that runs many short
// loops in a row (a network forward pass of one sample is a handful of 0.05–0.5 ms layers). Items are taken
// in index order by whichever worker is free (a shared counter): items of very different cost (a grasp
// hypothesis dropped before closing next to one whose 6-D hull takes 20 ms) keep both workers busy to the
// end of the loop. Each item's computation does not depend on its worker, so results are the same for any
// thread count and schedule. Owned by one caller at a time (a per-thread workspace); not for nested use from
// inside its own loop.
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
#include <string>
#include <system_error>
#include <thread>
#include <type_traits>
#include <vector>

#include "core/parallel.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::detail {

class WorkerPool {
 public:
  /// How long a waiting thread spins before it sleeps.
  static constexpr std::chrono::microseconds kSpin{200};

  /// A pool of `workers` workers: the calling thread and workers − 1 threads.
  /// Throws vhgrasp::Error when the system refuses a thread (a process or memory limit), after stopping
  /// the threads already started.
  explicit WorkerPool(int workers)
      : spin_(workers <= AvailableCpus()), failures_(static_cast<std::size_t>(std::max(1, workers))) {
    for (int t = 1; t < workers; ++t) {
      try {
        threads_.emplace_back([this, t] { Loop(t); });
      } catch (const std::system_error& e) {
        Stop();
        throw Error("cannot start worker thread " + std::to_string(t + 1) + " of " + std::to_string(workers) +
                    " (" + e.what() + "): the system refuses more threads; ask for fewer (--threads)");
      }
    }
  }
  ~WorkerPool() { Stop(); }
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

 private:
  void Stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
      generation_.fetch_add(1, std::memory_order_release);
    }
    wake_.notify_all();
    for (auto& th : threads_) th.join();
    threads_.clear();
  }

 public:
  int workers() const { return static_cast<int>(threads_.size()) + 1; }

  /// Runs fn(worker, i) for every i in [0, count) on min(use, workers(), count) workers, each taking the next
  /// item not yet taken. A worker whose item throws takes no more; once all have stopped, the exception of
  /// the lowest item that threw is rethrown (the same whatever the schedule: every item below it was run).
  template <class Fn>
  void Run(long long count, int use, Fn&& fn) {
    if (count <= 0) return;
    const int w = static_cast<int>(std::max<long long>(1, std::min<long long>({use, workers(), count})));
    // The job as a plain function pointer and context (no std::function: it would allocate per loop).
    struct Job {
      std::remove_reference_t<Fn>* fn;
      long long count;
      std::atomic<long long> next{0};
      std::vector<Failure>* failures;
    } job{&fn, count, {}, &failures_};
    const auto run = [](void* context, int t) {
      Job& j = *static_cast<Job*>(context);
      for (long long i = j.next.fetch_add(1, std::memory_order_relaxed); i < j.count;
           i = j.next.fetch_add(1, std::memory_order_relaxed)) {
        try {
          (*j.fn)(t, i);
        } catch (...) {
          (*j.failures)[static_cast<std::size_t>(t)] = {i, std::current_exception()};
          return;
        }
      }
    };
    for (auto& f : failures_) f = Failure{};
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
    run(&job, 0);
    if (!SpinUntil([this] { return pending_.load(std::memory_order_acquire) == 0; })) {
      std::unique_lock<std::mutex> lock(mutex_);
      done_.wait(lock, [this] { return pending_.load(std::memory_order_acquire) == 0; });
    }
    const Failure* first = nullptr;
    for (const Failure& f : failures_) {
      if (f.error && (first == nullptr || f.item < first->item)) first = &f;
    }
    if (first != nullptr) std::rethrow_exception(first->error);
  }

 private:
  struct Failure {
    long long item = 0;
    std::exception_ptr error;
  };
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
        run_(context_, t);  // catches what the items throw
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
  int sleeping_ = 0;               ///< workers asleep on wake_ (under mutex_)
  std::vector<Failure> failures_;  ///< per worker: the item that threw and its exception
};

}  // namespace vhgrasp::detail
