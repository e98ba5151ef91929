#pragma once
// Private: the layer kernels. Every layer has a reference (plain nested loops, the oracle) and a fast
// version.

#include <vector>

#include "core/worker_pool.hpp"
#include "nn/gemm.hpp"
#include "vhgrasp/nn/network.hpp"

namespace vhgrasp::nn::detail {

/// Convolution weights re-laid for a micro-kernel: panels of mr output channels, [panel][k][mr], zero-padded.
struct PackedConv {
  int mr = 0;
  int k = 0;  ///< Cin·kD·kH·kW
  std::vector<float> a;
};
PackedConv PackConv(const Layer& layer, const GemmKernel& kernel);

/// Scratch of one worker: a packed input panel and its gather offsets.
struct ConvScratch {
  Tensor panel;                     ///< k × nr, 64-byte aligned
  std::vector<long> column_offset;  ///< the panel's runs: (first column, length, input offset) triples
};

/// The number of elements of a shape, or −1 when it exceeds 2³⁰ (the engine's limit per sample) or a
/// dimension is not positive.
long long Elements(const std::vector<int>& shape);

/// Output shape (per sample) of a layer for its input shapes; throws ModelError naming the layer.
std::vector<int> OutputShape(const Layer& layer, const std::vector<std::vector<int>>& input_shapes,
                             const std::string& source);

void RunReference(const Layer& layer, const std::vector<const Tensor*>& inputs, Tensor& output);
/// Fast kernels; packed is needed for conv3d. scratch holds one ConvScratch per worker (resized here); relay
/// holds a padded, phase-split copy of a convolution's input when it has padding or an x stride > 1.
/// pool, when given, runs the parallel loops on threads that stay alive between calls (else threads are
/// started per loop); the results are the same either way.
void RunFast(const Layer& layer, const std::vector<const Tensor*>& inputs, Tensor& output,
             const PackedConv* packed, const GemmKernel& kernel, std::vector<ConvScratch>& scratch,
             Tensor& relay, int threads, vhgrasp::detail::WorkerPool* pool = nullptr);

}  // namespace vhgrasp::nn::detail
