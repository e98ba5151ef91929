#pragma once
// Private: a small pool of threads that stay alive between parallel loops, for code that runs many short
// loops in a row (a network forward pass is a handful of ~0.1–0.5 ms layers, and starting threads for each
// cost as much as the work). The schedule is ParallelFor's — worker t takes i = t, t + workers, ... — so
// results are the same as with ParallelFor and any thread count. Owned by one caller at a time (a per-thread
// workspace); not for nested use from inside its own loop.

#include <algorithm>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace vhgrasp::detail {

class WorkerPool {
 public:
  /// A pool of `workers` workers: the calling thread and workers − 1 threads.
  explicit WorkerPool(int workers) : errors_(static_cast<std::size_t>(std::max(1, workers))) {
    for (int t = 1; t < workers; ++t) threads_.emplace_back([this, t] { Loop(t); });
  }
  ~WorkerPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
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
    {
      std::lock_guard<std::mutex> lock(mutex_);
      run_ = run;
      context_ = &job;
      use_ = w;
      pending_ = w - 1;
      for (auto& e : errors_) e = nullptr;
      ++generation_;
    }
    if (w > 1) wake_.notify_all();
    try {
      run(&job, 0);
    } catch (...) {
      errors_[0] = std::current_exception();
    }
    {
      std::unique_lock<std::mutex> lock(mutex_);
      done_.wait(lock, [this] { return pending_ == 0; });
      run_ = nullptr;
      context_ = nullptr;
    }
    for (const auto& e : errors_) {
      if (e) std::rethrow_exception(e);
    }
  }

 private:
  void Loop(int t) {
    long long seen = 0;
    for (;;) {
      void (*run)(void*, int) = nullptr;
      void* context = nullptr;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || (generation_ != seen && t < use_); });
        if (stop_) return;
        seen = generation_;
        run = run_;
        context = context_;
      }
      try {
        run(context, t);
      } catch (...) {
        errors_[static_cast<std::size_t>(t)] = std::current_exception();
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        --pending_;
      }
      done_.notify_one();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::vector<std::thread> threads_;
  void (*run_)(void*, int) = nullptr;  ///< the current loop, with its context
  void* context_ = nullptr;
  long long generation_ = 0;
  int use_ = 0;
  int pending_ = 0;
  bool stop_ = false;
  std::vector<std::exception_ptr> errors_;
};

}  // namespace vhgrasp::detail
