// The micro-kernel template, included by gemm_portable.cpp, gemm_avx2.cpp and gemm_avx512.cpp inside their own
// namespaces and compiled with their own instruction-set flags. GCC vector extensions: V holds VL floats; the
// compiler maps them onto SSE, AVX2 or AVX-512 registers and fuses the multiply-adds (-ffp-contract=fast).

// The includer defines kMr, kNv, kVl (constexpr int) and the vector types V (kVl floats, aligned) and VU (the
// same, unaligned); GCC does not take a dependent vector_size inside a template.
struct Micro {
  static constexpr int MR = kMr;
  static constexpr int NV = kNv;
  static constexpr int VL = kVl;
  static constexpr int kNr = NV * VL;

  static void Tile(int k, const float* a, const float* b, const float* bias, float* c, long ldc, int rows,
                   int cols) {
    V acc[MR][NV];
#pragma GCC unroll 16
    for (int i = 0; i < MR; ++i) {
      const float init = (bias != nullptr && i < rows) ? bias[i] : 0.0F;
#pragma GCC unroll 8
      for (int v = 0; v < NV; ++v) acc[i][v] = V{} + init;
    }
    for (int kk = 0; kk < k; ++kk) {
      V bv[NV];
#pragma GCC unroll 8
      for (int v = 0; v < NV; ++v) bv[v] = *reinterpret_cast<const V*>(b + kk * kNr + v * VL);
      const float* ak = a + kk * MR;
#pragma GCC unroll 16
      for (int i = 0; i < MR; ++i) {
        const float s = ak[i];
#pragma GCC unroll 8
        for (int v = 0; v < NV; ++v) acc[i][v] += bv[v] * s;
      }
    }
    if (rows == MR && cols == kNr) {
#pragma GCC unroll 16
      for (int i = 0; i < MR; ++i) {
#pragma GCC unroll 8
        for (int v = 0; v < NV; ++v) *reinterpret_cast<VU*>(c + i * ldc + v * VL) = acc[i][v];
      }
      return;
    }
    alignas(64) float tmp[MR][kNr];
    std::memcpy(tmp, acc, sizeof tmp);
    for (int i = 0; i < rows; ++i) std::memcpy(c + i * ldc, tmp[i], static_cast<std::size_t>(cols) * sizeof(float));
  }

  // Copies the runs of a convolution panel: for each weight index k, runs (first column, length, offset)
  // triples of src + kernel_offset[k] into row k of the panel, whole vectors at a time. Reads and writes may
  // pass a run's end by up to VL − 1 floats (the next run, or the next row, overwrites them; tensors keep that
  // much slack at their end).
  static void PackRuns(int k, const float* src, const long* kernel_offset, const long* runs, int run_values,
                       float* panel, int nr, int cols) {
    for (int kk = 0; kk < k; ++kk) {
      const float* base = src + kernel_offset[kk];
      float* dst = panel + static_cast<long>(kk) * nr;
      for (int r = 0; r < run_values; r += 3) {
        float* d = dst + runs[r];
        const float* s = base + runs[r + 2];
        const long len = runs[r + 1];
        for (long t = 0; t < len; t += VL) *reinterpret_cast<VU*>(d + t) = *reinterpret_cast<const VU*>(s + t);
      }
      for (int j = cols; j < nr; ++j) dst[j] = 0.0F;
    }
  }

  static float Dot(const float* x, const float* y, int n) {
    V s0{};
    V s1{};
    int i = 0;
    for (; i + 2 * VL <= n; i += 2 * VL) {
      s0 += *reinterpret_cast<const VU*>(x + i) * *reinterpret_cast<const VU*>(y + i);
      s1 += *reinterpret_cast<const VU*>(x + i + VL) * *reinterpret_cast<const VU*>(y + i + VL);
    }
    s0 += s1;
    float total = 0.0F;
    for (int v = 0; v < VL; ++v) total += s0[v];
    for (; i < n; ++i) total += x[i] * y[i];
    return total;
  }
};
