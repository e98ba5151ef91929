// The portable micro-kernel: 4 rows × 2 vectors of 4 floats. Compiled with its own flags
// (src/CMakeLists.txt).
#include <cstring>

#include "nn/gemm.hpp"

namespace vhgrasp::nn::detail {
namespace portable {
namespace {
constexpr int kMr = 4;
constexpr int kNv = 2;
constexpr int kVl = 4;
typedef float V __attribute__((vector_size(kVl * 4), aligned(kVl * 4)));
typedef float VU __attribute__((vector_size(kVl * 4), aligned(4)));
#include "nn/gemm_kernel.inc"  // NOLINT: the kernel body, instantiated for this instruction set
using K = Micro;
}  // namespace
}  // namespace portable

const GemmKernel& PortableKernel() {
  static const GemmKernel kernel{
      "portable", 4, portable::K::kNr, &portable::K::Tile, &portable::K::Dot, &portable::K::PackRuns};
  return kernel;
}

}  // namespace vhgrasp::nn::detail

namespace vhgrasp::nn::detail {

const GemmKernel& BestKernel() {
  static const GemmKernel& best = []() -> const GemmKernel& {
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f")) return Avx512Kernel();
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return Avx2Kernel();
    return PortableKernel();
  }();
  return best;
}

}  // namespace vhgrasp::nn::detail
