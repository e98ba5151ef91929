// The avx512f kernels: tiles of up to 14 positions × 32 channels (28 of the 32 vector registers). Compiled
// with its own flags (src/CMakeLists.txt).
#include <cstring>
#include <utility>

#include "nn/kernels.hpp"

namespace vhgrasp::nn::detail {
namespace avx512 {
namespace {
constexpr int kVl = 16;
constexpr int kDenseRows = 4;
constexpr int kDenseSamples = 4;
constexpr int kMaxPositions = 14;
typedef float V __attribute__((vector_size(kVl * 4), aligned(kVl * 4)));
typedef float VU __attribute__((vector_size(kVl * 4), aligned(4)));
#include "nn/kernel_body.inc"  // NOLINT: the kernel bodies, instantiated for this instruction set
}  // namespace
}  // namespace avx512

const SimdKernel& Avx512Kernel() {
  static const SimdKernel kernel = avx512::Simd::Make(kAvx512Name);
  return kernel;
}

}  // namespace vhgrasp::nn::detail
