// The avx2+fma micro-kernel: 6 rows × 2 vectors of 8 floats. Compiled with its own flags
// (src/CMakeLists.txt).
#include <cstring>

#include "nn/gemm.hpp"

namespace vhgrasp::nn::detail {
namespace avx2 {
namespace {
constexpr int kMr = 6;
constexpr int kNv = 2;
constexpr int kVl = 8;
typedef float V __attribute__((vector_size(kVl * 4), aligned(kVl * 4)));
typedef float VU __attribute__((vector_size(kVl * 4), aligned(4)));
#include "nn/gemm_kernel.inc"  // NOLINT: the kernel body, instantiated for this instruction set
using K = Micro;
}  // namespace
}  // namespace avx2

const GemmKernel& Avx2Kernel() {
  static const GemmKernel kernel{"avx2+fma",        6, avx2::K::kNr, &avx2::K::Tile, &avx2::K::Dot,
                                 &avx2::K::PackRuns};
  return kernel;
}

}  // namespace vhgrasp::nn::detail
