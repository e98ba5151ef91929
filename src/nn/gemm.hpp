#pragma once
// Private: the GEMM micro-kernels behind the fast convolution and dense layers, one per instruction set,
// chosen at run time (the default build has no -march=native).

#include <string_view>

namespace vhgrasp::nn::detail {

/// One micro-kernel: C[i][j] = bias[i] + Σ_k A[k·mr + i] · B[k·nr + j] for i < rows, j < cols, where A is a
/// packed mr-row panel of the weights and B a packed nr-column panel of the input (64-byte aligned). C is
/// row-major with leading dimension ldc. bias may be null.
struct GemmKernel {
  std::string_view name;
  int mr = 0;
  int nr = 0;
  void (*tile)(int k, const float* a, const float* b, const float* bias, float* c, long ldc, int rows,
               int cols) = nullptr;
  /// Σ x[i]·y[i], i < n (dense layers).
  float (*dot)(const float* x, const float* y, int n) = nullptr;
  /// Fills a k × nr convolution panel from runs (see gemm_kernel.inc), zeroing columns cols..nr−1.
  void (*pack_runs)(int k, const float* src, const long* kernel_offset, const long* runs, int run_values,
                    float* panel, int nr, int cols) = nullptr;
};

const GemmKernel& PortableKernel();
const GemmKernel& Avx2Kernel();    // only call when the CPU has AVX2 and FMA
const GemmKernel& Avx512Kernel();  // only call when the CPU has AVX-512F
/// The fastest kernel this CPU runs.
const GemmKernel& BestKernel();

}  // namespace vhgrasp::nn::detail
