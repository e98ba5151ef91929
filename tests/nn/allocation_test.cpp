// A repeated forward pass allocates nothing: its own binary, because it replaces the global operator new to
// count calls. (Tensor storage comes from aligned_alloc, which this does not see; Workspace::allocated_bytes
// covers that in network_test.cpp.)
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "design_network.hpp"
#include "test_util.hpp"
#include "vhgrasp/nn/network.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n > 0 ? n : 1)) return p;
  throw std::bad_alloc();
}
// The replacement pairs malloc with free; GCC's -Wmismatched-new-delete sees only "free after new".
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace vhgrasp::nn {
namespace {

TEST(NnAllocation, ARepeatedForwardPassAllocatesNothing) {
  const Network net = testing::DesignNetwork(1);
  Rng rng(3);
  for (const int batch : {1, 5}) {
    for (const int threads : {1, 2}) {
      const Tensor voxels = testing::RandomTensor({batch, 2, 32, 32, 32}, rng);
      const Tensor pose = testing::RandomTensor({batch, 12}, rng);
      const std::vector<const Tensor*> inputs = {&voxels, &pose};
      Workspace ws;
      Tensor out;
      const ThreadPool pool(threads);
      Network::RunOptions options;
      options.pool = &pool;
      net.Run(inputs, out, ws, options);  // the first call sizes the workspace
      const long before = g_allocations.load();
      net.Run(inputs, out, ws, options);
      EXPECT_EQ(g_allocations.load() - before, 0) << "batch " << batch << ", " << threads << " threads";
      ASSERT_EQ(out.dim(0), batch);
    }
  }
}

}  // namespace
}  // namespace vhgrasp::nn
