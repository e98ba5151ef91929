#pragma once
// The worker threads of the library's parallel loops: one pool, made and owned by the caller and passed to
// what it runs (pipeline::RunArgs::pool, planning::SurfacePlanner::Plan, gpis::Model::PredictBatch, ...).
// There is no global pool: a function given no pool runs its loops on the calling thread.

#include <memory>
#include <type_traits>

namespace vhgrasp {

/// A pool of `threads()` workers: the thread that calls ParallelFor and threads() − 1 threads that wait
/// between loops (spinning for 0.2 ms, then asleep). Thread-safe: a loop started while another caller's loop
/// runs on the pool, or from inside one of its own loops (a trial's stages inside the evaluation's loop over
/// trials), runs on its calling thread alone. Results never depend on which: the library's loops compute each
/// item the same way whatever the worker.
class ThreadPool {
 public:
  /// threads: the workers (0: one per CPU this process may run on, its affinity mask; what taskset, cpusets
  /// and Slurm leave it). Throws InvalidArgument for a negative count or more than 1024.
  explicit ThreadPool(int threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const;

  /// Runs fn(worker, i) for every i in [0, count), worker in [0, min(threads(), count)) (0 when the loop runs
  /// on the calling thread alone, see above): items are taken in index order by whichever worker is free, so
  /// which worker runs an item varies from run to run; fn must compute item i the same way on any worker
  /// (per-worker scratch is fine). A worker whose item throws takes no more; once every worker has stopped,
  /// the exception of the lowest item that threw is rethrown.
  template <class Fn>
  void ParallelFor(long long count, Fn&& fn) const {
    using F = std::remove_reference_t<Fn>;
    Run(
        count, [](void* f, int worker, long long i) { (*static_cast<F*>(f))(worker, i); },
        const_cast<void*>(static_cast<const void*>(std::addressof(fn))));
  }

 private:
  void Run(long long count, void (*body)(void*, int, long long), void* context) const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vhgrasp
