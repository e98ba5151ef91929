#pragma once
// Private: the SIMD kernels behind the fast convolution and dense layers, one set per instruction set, chosen
// at run time (the default build has no -march=native).

#include <string_view>

namespace vhgrasp::nn::detail {

/// What a convolution applies to its outputs as it stores them (an activation layer fused into it).
enum class Activation { kNone, kReLU, kLeakyReLU };

/// One direct-convolution tile: `positions` consecutive outputs along x of one output row, for one block of
/// `oc_block` output channels:
///   out[c · channel_stride + p] = act(bias[c] + Σ_k weights[k · oc_block + c] · in[offset[k] + p])
/// for c < channels, p < positions. The input has been re-laid so that consecutive outputs read consecutive
/// inputs for every weight index k (padding and x stride resolved, see layers.cpp). weights and bias are the
/// block's, zero-padded to oc_block channels and 64-byte aligned.
struct ConvTile {
  int k = 0;
  const float* in = nullptr;
  const long* offset = nullptr;
  const float* weights = nullptr;
  const float* bias = nullptr;
  float* out = nullptr;
  long channel_stride = 0;
  int channels = 0;
  Activation activation = Activation::kNone;
  float negative_slope = 0.0F;
};

/// A block of a dense layer: rows × samples dot products of n features,
///   out[s · out_stride + r] = bias[r] + Σ_i weights[r · weight_stride + i] · in[s · in_stride + i],
/// each summed in the same order whatever the block's shape (so a sample's result does not depend on the
/// batch). bias may be null.
struct DenseTile {
  int n = 0;
  const float* weights = nullptr;
  long weight_stride = 0;
  const float* in = nullptr;
  long in_stride = 0;
  const float* bias = nullptr;
  float* out = nullptr;
  long out_stride = 0;
};

struct SimdKernel {
  /// The largest number of positions one tile computes (its accumulators fill the vector registers).
  static constexpr int kMaxPositionsLimit = 16;

  std::string_view name;
  int oc_block = 0;       ///< output channels per tile (two vectors)
  int max_positions = 0;  ///< ≤ kMaxPositionsLimit
  /// conv_tile[p] computes a tile of p positions, 1 ≤ p ≤ max_positions.
  void (*conv_tile[kMaxPositionsLimit + 1])(const ConvTile& tile) = {};
  static constexpr int kMaxDenseBlock = 4;
  int dense_rows = 0;     ///< ≤ kMaxDenseBlock weight rows per dense tile
  int dense_samples = 0;  ///< ≤ kMaxDenseBlock samples per dense tile
  /// dense_tile[r][s] computes r rows × s samples, 1 ≤ r ≤ dense_rows, 1 ≤ s ≤ dense_samples.
  void (*dense_tile[kMaxDenseBlock + 1][kMaxDenseBlock + 1])(const DenseTile& tile) = {};
};

/// The kernel sets' names, known without touching a kernel set: building one runs its own instructions.
inline constexpr std::string_view kPortableName = "portable";
inline constexpr std::string_view kAvx2Name = "avx2+fma";
inline constexpr std::string_view kAvx512Name = "avx512f";

const SimdKernel& PortableKernel();
const SimdKernel& Avx2Kernel();    // only call when the CPU has AVX2 and FMA
const SimdKernel& Avx512Kernel();  // only call when the CPU has AVX-512F
/// The fastest kernel set this CPU runs.
const SimdKernel& BestKernel();

}  // namespace vhgrasp::nn::detail
