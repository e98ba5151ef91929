// The portable kernels (SSE2 vectors of 4 floats): tiles of up to 6 positions × 8 channels. Compiled with its
// own flags (src/CMakeLists.txt).
#include <cstring>
#include <utility>

#include "nn/kernels.hpp"

namespace vhgrasp::nn::detail {
namespace portable {
namespace {
constexpr int kVl = 4;
constexpr int kDenseRows = 4;
constexpr int kDenseSamples = 2;
constexpr int kMaxPositions = 6;
typedef float V __attribute__((vector_size(kVl * 4), aligned(kVl * 4)));
typedef float VU __attribute__((vector_size(kVl * 4), aligned(4)));
#include "nn/kernel_body.inc"  // NOLINT: the kernel bodies, instantiated for this instruction set
}  // namespace
}  // namespace portable

const SimdKernel& PortableKernel() {
  static const SimdKernel kernel = portable::Simd::Make(kPortableName);
  return kernel;
}

const SimdKernel& BestKernel() {
  static const SimdKernel& best = []() -> const SimdKernel& {
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f")) return Avx512Kernel();
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return Avx2Kernel();
    return PortableKernel();
  }();
  return best;
}

}  // namespace vhgrasp::nn::detail
