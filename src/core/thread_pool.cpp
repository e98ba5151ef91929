#include "vhgrasp/core/thread_pool.hpp"

#include <mutex>
#include <string>

#include "core/worker_pool.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp {

struct ThreadPool::Impl {
  explicit Impl(int workers) : threads(workers), pool(workers) {}
  const int threads;
  detail::WorkerPool pool;
  std::mutex busy;  ///< held by the caller whose loop runs on the pool
};

namespace {

/// The pool whose loop this thread is running an item of, if any: a loop it starts on that pool runs here.
thread_local const void* running_on = nullptr;

/// Marks the current thread as running an item of `pool` for its lifetime (restoring what was marked).
class RunningOn {
 public:
  explicit RunningOn(const void* pool) : previous_(running_on) { running_on = pool; }
  ~RunningOn() { running_on = previous_; }
  RunningOn(const RunningOn&) = delete;
  RunningOn& operator=(const RunningOn&) = delete;

 private:
  const void* previous_;
};

int CheckedThreads(int threads) {
  if (threads < 0 || threads > 1024)
    throw InvalidArgument("ThreadPool: threads = " + std::to_string(threads) +
                          "; expected 0 (every CPU of the affinity mask) to 1024");
  return threads == 0 ? detail::AvailableCpus() : threads;
}

}  // namespace

ThreadPool::ThreadPool(int threads) : impl_(std::make_unique<Impl>(CheckedThreads(threads))) {}
ThreadPool::~ThreadPool() = default;

int ThreadPool::threads() const { return impl_->threads; }

void ThreadPool::Run(long long count, void (*body)(void*, int, long long), void* context) const {
  if (count <= 0) return;
  const bool nested = running_on == impl_.get();
  std::unique_lock<std::mutex> lock(impl_->busy, std::defer_lock);
  if (impl_->threads == 1 || count == 1 || nested || !lock.try_lock()) {
    for (long long i = 0; i < count; ++i) body(context, 0, i);
    return;
  }
  impl_->pool.Run(count, impl_->threads, [&](int worker, long long i) {
    const RunningOn mark(impl_.get());
    body(context, worker, i);
  });
}

}  // namespace vhgrasp
