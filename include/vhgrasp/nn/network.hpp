#pragma once
/// \file
/// The S6 inference engine: a small layer graph (design §5 "Network") loaded from a `.vgnn` model file
/// (design §6), run on batches with reference (nested loops) or fast (direct convolution tiles in registers,
/// AVX-512 / AVX2 / SSE2 chosen at run time) kernels.

#include <array>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/nn/tensor.hpp"

namespace vhgrasp::nn {

enum class LayerKind {
  kConv3d,
  kMaxPool3d,
  kDense,
  kReLU,
  kLeakyReLU,
  kSigmoid,
  kDropout,
  kFlatten,
  kConcat
};
std::string_view ToString(LayerKind kind);
/// "conv3d", "maxpool3d", "dense", "relu", "leaky_relu", "sigmoid", "dropout", "flatten", "concat"; throws
/// InvalidArgument otherwise.
LayerKind ParseLayerKind(std::string_view text);

/// One node of the graph. Shapes exclude the batch dimension.
struct Layer {
  std::string name;
  LayerKind kind = LayerKind::kReLU;
  std::vector<std::string> inputs;     ///< graph inputs or earlier layers; concat takes several, the rest one
  std::array<int, 3> kernel{1, 1, 1};  ///< conv3d, maxpool3d (D, H, W)
  std::array<int, 3> stride{1, 1, 1};  ///< conv3d, maxpool3d; maxpool's default is its kernel
  std::array<int, 3> padding{0, 0, 0};  ///< conv3d (zeros), maxpool3d (ignored cells)
  int out_channels = 0;                 ///< conv3d
  int out_features = 0;                 ///< dense
  float negative_slope = 0.01F;         ///< leaky_relu
  float dropout_p = 0.5F;               ///< dropout: identity at inference, kept for the record
  Tensor weight;                        ///< conv3d: Cout×Cin×kD×kH×kW; dense: out×in (PyTorch's layouts)
  Tensor bias;                          ///< Cout or out; empty: none
  std::vector<int> output_shape;        ///< filled by Network::Build
};

/// A named input, its per-sample shape, and its normalization x' = (x − mean) / std, per channel (first
/// dimension); empty mean / std: none.
struct InputSpec {
  std::string name;
  std::vector<int> shape;
  std::vector<float> mean;
  std::vector<float> std;
};

/// Which kernels run.
enum class Path { kReference, kFast };

/// Per-thread scratch buffers (activations, re-laid convolution inputs). One per thread; reused across calls,
/// so a workspace stops allocating after its first call with the largest batch.
class Workspace {
 public:
  Workspace();
  ~Workspace();
  Workspace(Workspace&&) noexcept;
  Workspace& operator=(Workspace&&) noexcept;
  /// Bytes held by the buffers (for checking that repeated calls do not allocate).
  std::size_t allocated_bytes() const;

 private:
  friend class Network;  // the only user of the buffers, whose type stays in the engine's sources
  struct Buffers;
  Buffers& buffers() { return *buffers_; }
  std::unique_ptr<Buffers> buffers_;
};

/// A loaded network. Immutable after loading and safe to share between threads; every call takes its own
/// Workspace (the engine keeps no scratch state of its own).
class Network {
 public:
  /// Checks the graph: known inputs, shapes that fit (a conv kernel larger than its input, a dense layer
  /// whose weight does not match its input size, concat of different batch-free ranks...), weights present
  /// with the right element counts and finite. Throws ModelError naming the layer, what was expected and
  /// what was found.
  static Network Build(std::vector<InputSpec> inputs, std::vector<Layer> layers, std::string output,
                       std::string provenance_json = "{}", const std::string& source = "network");

  /// Reads a .vgnn file (design §6): magic "VGNN", uint32 version 1, uint64 header length, the JSON header,
  /// then every layer's weight and bias as little-endian float32 in layer order. Throws IoError for an
  /// unreadable file and ModelError for any mismatch (bad magic, unknown version or layer type, a weight
  /// count that does not fit, a truncated file, NaN or Inf weights), naming the layer and expected vs found.
  static Network Load(const std::filesystem::path& path);
  /// The same from bytes in memory; source names them in errors.
  static Network FromBytes(std::string_view bytes, const std::string& source);
  /// The .vgnn bytes of this network (the loader's inverse).
  std::string ToBytes() const;
  /// Writes ToBytes() atomically.
  void Save(const std::filesystem::path& path) const;

  const std::vector<InputSpec>& inputs() const { return inputs_; }
  const std::vector<Layer>& layers() const { return layers_; }
  const std::string& output() const { return output_; }
  const std::vector<int>& output_shape() const;
  const std::string& provenance_json() const { return provenance_json_; }
  /// The hand the network was trained for (the header's `hand`; empty when the file names none) and the
  /// SHA-256 of that hand file (`hand_sha256`; empty when unknown).
  const std::string& hand() const { return hand_; }
  const std::string& hand_sha256() const { return hand_sha256_; }
  void SetHand(std::string hand, std::string hand_sha256) {
    hand_ = std::move(hand);
    hand_sha256_ = std::move(hand_sha256);
  }
  /// Multiply-adds per sample of the convolutions and dense layers.
  long long MultiplyAdds() const;

  struct RunOptions {
    Path path = Path::kFast;
    /// The workers within one call, owned by the caller (none: the calling thread); results do not depend
    /// on it.
    const ThreadPool* pool = nullptr;
  };
  /// Runs a batch: one tensor per input, in inputs() order, each N × its shape (the same N). output gets
  /// N × output_shape(). Throws InvalidArgument for missing inputs or wrong shapes.
  void Run(const std::vector<const Tensor*>& inputs, Tensor& output, Workspace& workspace,
           const RunOptions& options) const;
  void Run(const std::vector<const Tensor*>& inputs, Tensor& output, Workspace& workspace) const {
    Run(inputs, output, workspace, RunOptions{});
  }

 private:
  std::vector<InputSpec> inputs_;
  std::vector<Layer> layers_;
  std::string output_;
  std::string provenance_json_;
  std::string hand_, hand_sha256_;
  struct Packed;  ///< weights re-laid for the fast kernels, made once at load
  std::shared_ptr<const Packed> packed_;
  /// Runs layers [begin, end) on graph_inputs (normalized), reading earlier layers' outputs from and leaving
  /// the activations in buf.
  void RunGraph(const std::vector<const Tensor*>& graph_inputs, Workspace::Buffers& buf, Path path,
                const ThreadPool* pool, std::size_t begin, std::size_t end) const;
  /// Per layer: indices of its inputs (−1 − k for graph input k, else a layer index).
  std::vector<std::vector<int>> sources_;
  int output_index_ = -1;
  /// Batches on the fast path: layers [0, per_sample_end_) run one sample at a time, the rest on the batch;
  /// gathered_: the per-sample layers whose outputs are read after the split.
  std::size_t per_sample_end_ = 0;
  std::vector<std::size_t> gathered_;
};

/// The instruction set the fast kernels use on this machine: "avx512f", "avx2+fma" or "portable".
std::string_view SimdLevel();
/// Every level this CPU can run, fastest first (for tests that check each kernel).
std::vector<std::string_view> AvailableSimdLevels();

/// Runs one layer alone with the given kernels (for tests and benchmarks): inputs are N × shape tensors. simd
/// picks a fast kernel by name (one of AvailableSimdLevels()); empty: the fastest.
void RunLayer(const Layer& layer, const std::vector<const Tensor*>& inputs, Tensor& output, Path path,
              std::string_view simd = {});

}  // namespace vhgrasp::nn
