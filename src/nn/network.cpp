#include "vhgrasp/nn/network.hpp"

#include <cmath>
#include <map>
#include <optional>
#include <set>

#include "core/parallel.hpp"
#include "nn/layers.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::nn {

std::string_view SimdLevel() { return detail::BestKernel().name; }

std::vector<std::string_view> AvailableSimdLevels() {
  std::vector<std::string_view> levels;
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) levels.push_back(detail::kAvx512Name);
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) levels.push_back(detail::kAvx2Name);
  levels.push_back(detail::kPortableName);
  return levels;
}

struct Workspace::Buffers {
  std::vector<Tensor> activations;
  std::vector<Tensor> normalized;
  detail::Scratch scratch;
  /// Lists reused across calls (a repeated call allocates nothing).
  std::vector<const Tensor*> graph_inputs, args, sample;
  std::vector<int> shape;
  /// For batches on the fast path: one set of buffers per worker, each running one sample at a time, and
  /// the sample's inputs.
  std::vector<Buffers> workers;
  std::vector<Tensor> sample_inputs;

  /// Floats held by these buffers and their workers'.
  std::size_t AllocatedFloats() const {
    std::size_t n =
        scratch.relay.capacity() + scratch.kernel_offset.capacity() * sizeof(long) / sizeof(float);
    for (const auto& t : activations) n += t.capacity();
    for (const auto& t : normalized) n += t.capacity();
    for (const auto& t : sample_inputs) n += t.capacity();
    for (const auto& w : workers) n += w.AllocatedFloats();
    return n;
  }
};

Workspace::Workspace() : buffers_(std::make_unique<Buffers>()) {}
Workspace::~Workspace() = default;
Workspace::Workspace(Workspace&&) noexcept = default;
Workspace& Workspace::operator=(Workspace&&) noexcept = default;

std::size_t Workspace::allocated_bytes() const { return buffers_->AllocatedFloats() * sizeof(float); }

struct Network::Packed {
  const detail::SimdKernel* kernel = nullptr;
  std::vector<std::optional<detail::PackedConv>> conv;  ///< per layer
  /// Per layer: for a convolution, the ReLU or LeakyReLU layer fused into it (the convolution stores its
  /// outputs activated, in that layer's activation), else −1; fused[l] of the activation layer is −2 (it is
  /// skipped on the fast path). The reference path runs every layer as it is.
  std::vector<int> fused;
};

Network Network::Build(std::vector<InputSpec> inputs, std::vector<Layer> layers, std::string output,
                       std::string provenance_json, const std::string& source) {
  Network net;
  std::map<std::string, int> index;  // name → −1 − input, or layer
  std::map<std::string, std::vector<int>> shapes;
  if (inputs.empty()) throw ModelError(source, "(inputs)", "at least one input", "none");
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const InputSpec& in = inputs[i];
    if (in.name.empty() || index.count(in.name)) {
      throw ModelError(source, in.name, "a unique, non-empty input name",
                       in.name.empty() ? "an empty name" : "a duplicate");
    }
    if (in.shape.empty() || detail::Elements(in.shape) < 0) {
      throw ModelError(source, in.name, "a shape of positive dimensions, at most 2^30 elements",
                       Tensor::ShapeString(in.shape));
    }
    for (const auto* v : {&in.mean, &in.std}) {
      if (!v->empty() && static_cast<int>(v->size()) != in.shape[0]) {
        throw ModelError(source, in.name,
                         "normalization with " + std::to_string(in.shape[0]) + " values (one per channel)",
                         std::to_string(v->size()));
      }
    }
    for (float s : in.std) {
      if (!(s > 0.0F) || !std::isfinite(s)) throw ModelError(source, in.name, "std > 0", FormatValue(s));
    }
    for (float m : in.mean) {
      if (!std::isfinite(m)) throw ModelError(source, in.name, "a finite mean", FormatValue(m));
    }
    index[in.name] = -1 - static_cast<int>(i);
    shapes[in.name] = in.shape;
  }
  auto packed = std::make_shared<Packed>();
  packed->kernel = &detail::BestKernel();
  for (std::size_t li = 0; li < layers.size(); ++li) {
    Layer& l = layers[li];
    if (l.name.empty() || index.count(l.name)) {
      throw ModelError(source, l.name, "a unique, non-empty layer name",
                       l.name.empty() ? "an empty name" : "a duplicate");
    }
    std::vector<int> src;
    std::vector<std::vector<int>> in_shapes;
    for (const std::string& name : l.inputs) {
      const auto it = index.find(name);
      if (it == index.end())
        throw ModelError(source, l.name, "an input named by a graph input or an earlier layer",
                         "'" + name + "'");
      src.push_back(it->second);
      in_shapes.push_back(shapes[name]);
    }
    if (!detail::HasWeights(l.kind) && (l.weight.size() || l.bias.size())) {
      throw ModelError(source, l.name, "no weights for a " + std::string(ToString(l.kind)) + " layer",
                       "weights");
    }
    if (l.kind == LayerKind::kDropout && !(l.dropout_p >= 0.0F && l.dropout_p < 1.0F))
      throw ModelError(source, l.name, "a dropout p in [0, 1)", FormatValue(l.dropout_p));
    if (l.kind == LayerKind::kLeakyReLU && !std::isfinite(l.negative_slope))
      throw ModelError(source, l.name, "a finite negative_slope", FormatValue(l.negative_slope));
    l.output_shape = detail::OutputShape(l, in_shapes, source);
    for (const auto& [tensor, what] : {std::pair{&l.weight, "weight"}, {&l.bias, "bias"}}) {
      for (std::size_t i = 0; i < tensor->size(); ++i) {
        if (!std::isfinite((*tensor)[i])) {
          throw ModelError(source, l.name, "finite weights",
                           std::string(what) + "[" + std::to_string(i) + "] = " + FormatValue((*tensor)[i]));
        }
      }
    }
    packed->conv.emplace_back(
        l.kind == LayerKind::kConv3d ? std::optional(detail::PackConv(l, *packed->kernel)) : std::nullopt);
    index[l.name] = static_cast<int>(li);
    shapes[l.name] = l.output_shape;
    net.sources_.push_back(std::move(src));
  }
  const auto out = index.find(output);
  if (out == index.end() || out->second < 0) {
    throw ModelError(source, output, "an output naming a layer",
                     output.empty() ? "none" : "'" + output + "'");
  }
  net.inputs_ = std::move(inputs);
  net.layers_ = std::move(layers);
  net.output_ = std::move(output);
  net.output_index_ = out->second;
  net.provenance_json_ = std::move(provenance_json);
  // How Run splits a batch (see there): the layers up to the last convolution or pooling run per sample; of
  // those, the ones whose outputs later layers (or the caller) read are gathered into batch tensors.
  net.per_sample_end_ = 0;
  for (std::size_t li = 0; li < net.layers_.size(); ++li) {
    const LayerKind kind = net.layers_[li].kind;
    if (kind == LayerKind::kConv3d || kind == LayerKind::kMaxPool3d) net.per_sample_end_ = li + 1;
  }
  // A ReLU or LeakyReLU that is a convolution's only reader, where the convolution's own output is not the
  // network's, is fused into it (saving a pass over the output), when both are on the same side of the split.
  packed->fused.assign(net.layers_.size(), -1);
  for (std::size_t li = 0; li < net.layers_.size(); ++li) {
    if (net.layers_[li].kind != LayerKind::kConv3d || static_cast<int>(li) == net.output_index_) continue;
    std::vector<std::size_t> readers;
    for (std::size_t later = li + 1; later < net.layers_.size(); ++later) {
      for (int s : net.sources_[later]) {
        if (s == static_cast<int>(li)) readers.push_back(later);
      }
    }
    if (readers.size() != 1) continue;
    const std::size_t r = readers[0];
    const LayerKind kind = net.layers_[r].kind;
    const bool same_side = (li < net.per_sample_end_) == (r < net.per_sample_end_) || r == li + 1;
    if ((kind != LayerKind::kReLU && kind != LayerKind::kLeakyReLU) || !same_side) continue;
    packed->fused[li] = static_cast<int>(r);
    packed->fused[r] = -2;
    if (r == li + 1) net.per_sample_end_ = std::max(net.per_sample_end_, r + 1);
  }
  net.packed_ = std::move(packed);
  for (std::size_t li = 0; li < net.per_sample_end_; ++li) {
    bool needed = static_cast<int>(li) == net.output_index_;
    for (std::size_t later = net.per_sample_end_; later < net.layers_.size(); ++later) {
      for (int s : net.sources_[later]) needed = needed || s == static_cast<int>(li);
    }
    if (needed) net.gathered_.push_back(li);
  }
  return net;
}

const std::vector<int>& Network::output_shape() const {
  return layers_[static_cast<std::size_t>(output_index_)].output_shape;
}

long long Network::MultiplyAdds() const {
  long long total = 0;
  for (const Layer& l : layers_) {
    long long out = 1;
    for (int d : l.output_shape) out *= d;
    if (l.kind == LayerKind::kConv3d)
      total += out * static_cast<long long>(l.weight.size() / static_cast<std::size_t>(l.out_channels));
    if (l.kind == LayerKind::kDense) total += static_cast<long long>(l.weight.size());
  }
  return total;
}

void Network::Run(const std::vector<const Tensor*>& inputs, Tensor& output, Workspace& workspace,
                  const RunOptions& options) const {
  if (inputs.size() != inputs_.size()) {
    throw InvalidArgument("Network::Run: " + std::to_string(inputs.size()) +
                          " inputs given; the network takes " + std::to_string(inputs_.size()));
  }
  auto& buf = workspace.buffers();
  buf.activations.resize(layers_.size());
  buf.normalized.resize(inputs_.size());
  int n = -1;
  std::vector<const Tensor*>& graph_inputs = buf.graph_inputs;
  graph_inputs.resize(inputs.size());
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const InputSpec& spec = inputs_[i];
    const Tensor* t = inputs[i];
    const bool fits = t != nullptr && t->rank() == static_cast<int>(spec.shape.size()) + 1 &&
                      std::equal(spec.shape.begin(), spec.shape.end(), t->shape().begin() + 1);
    if (!fits || (n >= 0 && t->dim(0) != n)) {
      throw InvalidArgument("Network::Run: input '" + spec.name + "' must be N×" +
                            Tensor::ShapeString(spec.shape) + " with the same N as the others; found " +
                            (t ? t->ShapeString() : std::string("none")));
    }
    n = t->dim(0);
    if (spec.mean.empty() && spec.std.empty()) {
      graph_inputs[i] = t;
      continue;
    }
    Tensor& norm = buf.normalized[i];
    norm.Resize(t->shape());
    const std::size_t per_channel = t->size() / (static_cast<std::size_t>(n) * spec.shape[0]);
    for (std::size_t j = 0; j < t->size(); ++j) {
      const std::size_t c = (j / per_channel) % static_cast<std::size_t>(spec.shape[0]);
      const float m = spec.mean.empty() ? 0.0F : spec.mean[c];
      const float s = spec.std.empty() ? 1.0F : spec.std[c];
      norm[j] = ((*t)[j] - m) / s;
    }
    graph_inputs[i] = &norm;
  }
  const ThreadPool* pool = options.pool;
  if (options.path == Path::kReference || n <= 1) {
    RunGraph(graph_inputs, buf, options.path, pool, 0, layers_.size());
    output = buf.activations[static_cast<std::size_t>(output_index_)];
    return;
  }
  // A batch on the fast path runs the convolutions and pooling one sample at a time, samples spread over the
  // threads, and the layers after the last of them (dense ones) on the whole batch. Layer by layer, a whole
  // batch's convolution outputs (351 kB per sample for the design network's first) stream through memory,
  // where one sample's stay in the cache: 64 samples ran at 85 GFLOP/s against 122 for one. A dense layer, in
  // turn, reads its weights (3.5 MB for the design network's first) once per call: once per batch, not per
  // sample. Each sample's result is the same whatever the batch and the threads.
  const std::size_t split = per_sample_end_;
  buf.activations.resize(layers_.size());
  for (std::size_t li : gathered_) {
    buf.shape.assign(1, n);
    buf.shape.insert(buf.shape.end(), layers_[li].output_shape.begin(), layers_[li].output_shape.end());
    buf.activations[li].Resize(buf.shape);
  }
  const int workers = static_cast<int>(std::min<long long>(vhgrasp::detail::Workers(pool), n));
  if (buf.workers.size() < static_cast<std::size_t>(workers))
    buf.workers.resize(static_cast<std::size_t>(workers));
  const auto per_sample = [&](int set, long long b) {
    Workspace::Buffers& wb = buf.workers[static_cast<std::size_t>(set)];
    wb.sample_inputs.resize(graph_inputs.size());
    std::vector<const Tensor*>& sample = wb.sample;
    sample.resize(graph_inputs.size());
    for (std::size_t i = 0; i < graph_inputs.size(); ++i) {
      wb.shape.assign(1, 1);
      wb.shape.insert(wb.shape.end(), inputs_[i].shape.begin(), inputs_[i].shape.end());
      Tensor& t = wb.sample_inputs[i];
      t.Resize(wb.shape);
      const float* from = graph_inputs[i]->data() + static_cast<std::size_t>(b) * t.size();
      std::copy(from, from + t.size(), t.data());
      sample[i] = &t;
    }
    RunGraph(sample, wb, Path::kFast, nullptr, 0, split);
    for (std::size_t li : gathered_) {
      const Tensor& y = wb.activations[li];
      std::copy(y.data(), y.data() + y.size(),
                buf.activations[li].data() + static_cast<std::size_t>(b) * y.size());
    }
  };
  if (split > 0) {
    // One contiguous range of samples per buffer set, the set chosen by the range, not by the thread that
    // happens to take it: every call with this many workers uses every set, so the first call sizes them all
    // and a repeated one allocates nothing however the threads were scheduled (by thread, a worker that got
    // no sample in the first call, its thread still waking, sized its set in a later one).
    vhgrasp::detail::ParallelFor(pool, workers, [&](int, long long range) {
      const long long end = n * (range + 1) / workers;
      for (long long b = n * range / workers; b < end; ++b) per_sample(static_cast<int>(range), b);
    });
  }
  RunGraph(graph_inputs, buf, Path::kFast, pool, split, layers_.size());
  output = buf.activations[static_cast<std::size_t>(output_index_)];
}

void Network::RunGraph(const std::vector<const Tensor*>& graph_inputs, Workspace::Buffers& buf, Path path,
                       const ThreadPool* pool, std::size_t begin, std::size_t end) const {
  buf.activations.resize(layers_.size());
  std::vector<const Tensor*>& args = buf.args;
  for (std::size_t li = begin; li < end; ++li) {
    args.clear();
    for (int s : sources_[li]) {
      args.push_back(s < 0 ? graph_inputs[static_cast<std::size_t>(-1 - s)]
                           : &buf.activations[static_cast<std::size_t>(s)]);
    }
    const Layer& l = layers_[li];
    if (path == Path::kReference) {
      detail::RunReference(l, args, buf.activations[li]);
      continue;
    }
    const int fused = packed_->fused[li];
    if (fused == -2) continue;  // stored by the convolution it follows
    const auto& pc = packed_->conv[li];
    const Layer* act = fused >= 0 ? &layers_[static_cast<std::size_t>(fused)] : nullptr;
    detail::RunFast(l, args, buf.activations[act ? static_cast<std::size_t>(fused) : li], pc ? &*pc : nullptr,
                    *packed_->kernel, buf.scratch, pool,
                    !act                                 ? detail::Activation::kNone
                    : act->kind == LayerKind::kLeakyReLU ? detail::Activation::kLeakyReLU
                                                         : detail::Activation::kReLU,
                    act ? act->negative_slope : 0.0F);
  }
}

void RunLayer(const Layer& layer, const std::vector<const Tensor*>& inputs, Tensor& output, Path path,
              std::string_view simd) {
  if (path == Path::kReference) {
    detail::RunReference(layer, inputs, output);
    return;
  }
  const std::vector<std::string_view> levels = AvailableSimdLevels();
  if (!simd.empty() && std::find(levels.begin(), levels.end(), simd) == levels.end()) {
    throw InvalidArgument("RunLayer: instruction set '" + std::string(simd) + "' is not available here");
  }
  // By name: calling a kernel set this CPU lacks would run its instructions (SIGILL).
  const detail::SimdKernel& kernel = simd.empty()                  ? detail::BestKernel()
                                     : simd == detail::kAvx512Name ? detail::Avx512Kernel()
                                     : simd == detail::kAvx2Name   ? detail::Avx2Kernel()
                                                                   : detail::PortableKernel();
  std::optional<detail::PackedConv> packed;
  if (layer.kind == LayerKind::kConv3d) packed = detail::PackConv(layer, kernel);
  detail::Scratch scratch;
  detail::RunFast(layer, inputs, output, packed ? &*packed : nullptr, kernel, scratch);
}

}  // namespace vhgrasp::nn
