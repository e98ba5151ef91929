#pragma once
// Private: the layer kernels. Every layer has a reference (plain nested loops, the oracle) and a fast
// version.

#include <vector>

#include "nn/kernels.hpp"
#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/nn/network.hpp"

namespace vhgrasp::nn::detail {

/// Conv and dense layers carry a weight and a bias; no other kind does.
inline bool HasWeights(LayerKind k) { return k == LayerKind::kConv3d || k == LayerKind::kDense; }

/// Convolution weights re-laid for the direct-convolution tiles: blocks of oc_block output channels,
/// [block][k][oc_block] with k = (input channel, kz, ky, kx), zero-padded; the bias likewise
/// [block][oc_block].
struct PackedConv {
  int oc_block = 0;
  int k = 0;  ///< Cin·kD·kH·kW
  Tensor weights;
  Tensor bias;
};
PackedConv PackConv(const Layer& layer, const SimdKernel& kernel);

/// Reusable buffers of the fast layers, so that a repeated call allocates nothing.
struct Scratch {
  std::vector<long>
      kernel_offset;  ///< convolution: per weight index, the input offset from a tile's first input
  Tensor relay;       ///< convolution: a padded, phase-split copy of the input (see layers.cpp)
  std::vector<int> relay_index;  ///< convolution: where each input x lands in its re-laid row
  std::vector<int> shape;        ///< the output's shape
};

/// The number of elements of a shape, or −1 when it exceeds 2³⁰ (the engine's limit per sample) or a
/// dimension is not positive.
long long Elements(const std::vector<int>& shape);

/// Output shape (per sample) of a layer for its input shapes; throws ModelError naming the layer.
std::vector<int> OutputShape(const Layer& layer, const std::vector<std::vector<int>>& input_shapes,
                             const std::string& source);

void RunReference(const Layer& layer, const std::vector<const Tensor*>& inputs, Tensor& output);
/// Fast kernels; packed is needed for conv3d. activation (conv3d only) is applied to the convolution's
/// outputs as they are stored, in place of a ReLU or LeakyReLU layer that follows it (negative_slope for the
/// latter). pool, when given, runs the parallel loops worth spreading (else the calling thread does); the
/// results are the same either way and whatever the thread count.
void RunFast(const Layer& layer, const std::vector<const Tensor*>& inputs, Tensor& output,
             const PackedConv* packed, const SimdKernel& kernel, Scratch& scratch,
             const vhgrasp::ThreadPool* pool = nullptr, Activation activation = Activation::kNone,
             float negative_slope = 0.0F);

}  // namespace vhgrasp::nn::detail
