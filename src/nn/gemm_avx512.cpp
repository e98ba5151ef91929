// The avx512f micro-kernel: 8 rows × 3 vectors of 16 floats. Compiled with its own flags
// (src/CMakeLists.txt).
#include <immintrin.h>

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

// The panel copy with masked loads and stores: each run is written exactly, so no store overlaps the next
// run's (overlapping unaligned stores cost more than the copy itself here).
void PackRunsMasked(int k, const float* src, const long* kernel_offset, const long* runs, int run_values,
                    float* panel, int nr, int cols) {
  for (int kk = 0; kk < k; ++kk) {
    const float* base = src + kernel_offset[kk];
    float* dst = panel + static_cast<long>(kk) * nr;
    for (int r = 0; r < run_values; r += 3) {
      float* d = dst + runs[r];
      const float* s = base + runs[r + 2];
      const long len = runs[r + 1];
      long t = 0;
      for (; t + 16 <= len; t += 16) _mm512_storeu_ps(d + t, _mm512_loadu_ps(s + t));
      if (t < len) {
        const auto mask = static_cast<__mmask16>((1U << (len - t)) - 1U);
        _mm512_mask_storeu_ps(d + t, mask, _mm512_maskz_loadu_ps(mask, s + t));
      }
    }
    for (int j = cols; j < nr; ++j) dst[j] = 0.0F;
  }
}
}  // namespace
}  // namespace avx512

const GemmKernel& Avx512Kernel() {
  static const GemmKernel kernel{
      "avx512f", 8, avx512::K::kNr, &avx512::K::Tile, &avx512::K::Dot, &avx512::PackRunsMasked};
  return kernel;
}

}  // namespace vhgrasp::nn::detail
