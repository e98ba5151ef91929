// The kernel templates, included by kernels_portable.cpp, kernels_avx2.cpp and kernels_avx512.cpp inside their
// own namespaces and compiled with their own instruction-set flags. GCC vector extensions: V holds VL floats;
// the compiler maps them onto SSE, AVX2 or AVX-512 registers and fuses the multiply-adds (-ffp-contract=fast).

// The includer defines kVl, kMaxPositions, kDenseRows and kDenseSamples (constexpr int) and the vector types V (kVl floats, aligned) and
// VU (the same, unaligned); GCC does not take a dependent vector_size inside a template.
struct Simd {
  static constexpr int VL = kVl;
  static constexpr int kBlock = 2 * VL;  // output channels per tile

  // A direct convolution tile (kernels.hpp, ConvTile): NP positions × two vectors of output channels, every
  // accumulator in a register. Per weight index: two weight vectors, then one broadcast input per position.
  template <int NP>
  static void ConvTileN(const ConvTile& t) {
    V acc[NP][2];
    const V b0 = *reinterpret_cast<const V*>(t.bias);
    const V b1 = *reinterpret_cast<const V*>(t.bias + VL);
#pragma GCC unroll 16
    for (int p = 0; p < NP; ++p) {
      acc[p][0] = b0;
      acc[p][1] = b1;
    }
    const float* w = t.weights;
    for (int kk = 0; kk < t.k; ++kk, w += kBlock) {
      const float* in = t.in + t.offset[kk];
      const V w0 = *reinterpret_cast<const V*>(w);
      const V w1 = *reinterpret_cast<const V*>(w + VL);
#pragma GCC unroll 16
      for (int p = 0; p < NP; ++p) {
        const float s = in[p];
        acc[p][0] += w0 * s;
        acc[p][1] += w1 * s;
      }
    }
    // Position-major in registers, channel-major in the output: transposed through the stack.
    alignas(64) float tmp[NP][kBlock];
    std::memcpy(tmp, acc, sizeof tmp);
    for (int c = 0; c < t.channels; ++c) {
      float* o = t.out + c * t.channel_stride;
      switch (t.activation) {
        case Activation::kNone:
          for (int p = 0; p < NP; ++p) o[p] = tmp[p][c];
          break;
        case Activation::kReLU:
          for (int p = 0; p < NP; ++p) o[p] = tmp[p][c] > 0.0F ? tmp[p][c] : 0.0F;
          break;
        case Activation::kLeakyReLU:
          for (int p = 0; p < NP; ++p) o[p] = tmp[p][c] > 0.0F ? tmp[p][c] : tmp[p][c] * t.negative_slope;
          break;
      }
    }
  }

  template <int... I>
  static void FillConvTiles(SimdKernel& k, std::integer_sequence<int, I...>) {
    ((k.conv_tile[I + 1] = &ConvTileN<I + 1>), ...);
  }

  // A dense tile (kernels.hpp, DenseTile): R weight rows × S samples, one vector accumulator per dot product,
  // so each weight vector loaded serves S samples and each input vector R rows. Every dot product is summed
  // the same way (vector chunks in order, then its lanes in order, then the tail) whatever R and S.
  template <int R, int S>
  static void DenseTileN(const DenseTile& t) {
    V acc[R][S];
#pragma GCC unroll 4
    for (int r = 0; r < R; ++r) {
#pragma GCC unroll 4
      for (int s = 0; s < S; ++s) acc[r][s] = V{};
    }
    int i = 0;
    for (; i + VL <= t.n; i += VL) {
      V w[R];
#pragma GCC unroll 4
      for (int r = 0; r < R; ++r) w[r] = *reinterpret_cast<const VU*>(t.weights + r * t.weight_stride + i);
#pragma GCC unroll 4
      for (int s = 0; s < S; ++s) {
        const V x = *reinterpret_cast<const VU*>(t.in + s * t.in_stride + i);
#pragma GCC unroll 4
        for (int r = 0; r < R; ++r) acc[r][s] += w[r] * x;
      }
    }
    for (int r = 0; r < R; ++r) {
      for (int s = 0; s < S; ++s) {
        float total = 0.0F;
        for (int v = 0; v < VL; ++v) total += acc[r][s][v];
        for (int j = i; j < t.n; ++j) total += t.weights[r * t.weight_stride + j] * t.in[s * t.in_stride + j];
        t.out[s * t.out_stride + r] = (t.bias != nullptr ? t.bias[r] : 0.0F) + total;
      }
    }
  }

  template <int R, int... S>
  static void FillDenseRow(SimdKernel& k, std::integer_sequence<int, S...>) {
    ((k.dense_tile[R][S + 1] = &DenseTileN<R, S + 1>), ...);
  }
  template <int... R>
  static void FillDenseTiles(SimdKernel& k, std::integer_sequence<int, R...>) {
    (FillDenseRow<R + 1>(k, std::make_integer_sequence<int, kDenseSamples>()), ...);
  }

  static SimdKernel Make(std::string_view name) {
    static_assert(kMaxPositions <= SimdKernel::kMaxPositionsLimit);
    SimdKernel k;
    k.name = name;
    k.oc_block = kBlock;
    k.max_positions = kMaxPositions;
    FillConvTiles(k, std::make_integer_sequence<int, kMaxPositions>());
    static_assert(kDenseRows <= SimdKernel::kMaxDenseBlock && kDenseSamples <= SimdKernel::kMaxDenseBlock);
    k.dense_rows = kDenseRows;
    k.dense_samples = kDenseSamples;
    FillDenseTiles(k, std::make_integer_sequence<int, kDenseRows>());
    return k;
  }
};
