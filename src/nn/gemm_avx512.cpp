// The avx512f micro-kernel: 8 rows × 3 vectors of 16 floats. Compiled with its own flags
// (src/CMakeLists.txt).
#include <cstring>

#include "nn/gemm.hpp"

namespace vhgrasp::nn::detail {
namespace avx512 {
namespace {
constexpr int kMr = 8;
constexpr int kNv = 3;
constexpr int kVl = 16;
typedef float V __attribute__((vector_size(kVl * 4), aligned(kVl * 4)));
typedef float VU __attribute__((vector_size(kVl * 4), aligned(4)));
#include "nn/gemm_kernel.inc"  // NOLINT: the kernel body, instantiated for this instruction set
using K = Micro;
}  // namespace
}  // namespace avx512

const GemmKernel& Avx512Kernel() {
  static const GemmKernel kernel{"avx512f",           8, avx512::K::kNr, &avx512::K::Tile, &avx512::K::Dot,
                                 &avx512::K::PackRuns};
  return kernel;
}

}  // namespace vhgrasp::nn::detail
