// The avx2+fma kernels: tiles of up to 6 positions × 16 channels (12 of the 16 vector registers). Compiled
// with its own flags (src/CMakeLists.txt).
#include <cstring>
#include <utility>

#include "nn/kernels.hpp"

namespace vhgrasp::nn::detail {
namespace avx2 {
namespace {
constexpr int kVl = 8;
constexpr int kDenseRows = 4;
constexpr int kDenseSamples = 2;
constexpr int kMaxPositions = 6;
typedef float V __attribute__((vector_size(kVl * 4), aligned(kVl * 4)));
typedef float VU __attribute__((vector_size(kVl * 4), aligned(4)));
#include "nn/kernel_body.inc"  // NOLINT: the kernel bodies, instantiated for this instruction set
}  // namespace
}  // namespace avx2

const SimdKernel& Avx2Kernel() {
  static const SimdKernel kernel = avx2::Simd::Make(kAvx2Name);
  return kernel;
}

}  // namespace vhgrasp::nn::detail
