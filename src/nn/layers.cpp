#include "nn/layers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/parallel.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::nn::detail {
namespace {

long Product(const std::vector<int>& shape, std::size_t from = 0) {
  long n = 1;
  for (std::size_t i = from; i < shape.size(); ++i) n *= shape[i];
  return n;
}

std::string Shape(const std::vector<int>& s) { return Tensor::ShapeString(s); }

/// Output extent of a sliding window; < 1 when the window does not fit.
int Slide(int in, int kernel, int stride, int pad) { return (in + 2 * pad - kernel) / stride + 1; }

/// Per-sample shape of a batch tensor.
std::vector<int> SampleShape(const Tensor& t) {
  return std::vector<int>(t.shape().begin() + 1, t.shape().end());
}

}  // namespace

namespace {

std::vector<int> OutputShapeUnchecked(const Layer& l, const std::vector<std::vector<int>>& in,
                                      const std::string& source) {
  const auto fail = [&](const std::string& expected, const std::string& found) {
    throw ModelError(source, l.name, expected, found);
  };
  const std::size_t wanted = l.kind == LayerKind::kConcat ? 0 : 1;
  if (wanted == 1 && in.size() != 1) fail("1 input", std::to_string(in.size()));
  if (l.kind == LayerKind::kConcat && in.size() < 2)
    fail("at least 2 inputs to concat", std::to_string(in.size()));
  switch (l.kind) {
    case LayerKind::kConv3d:
    case LayerKind::kMaxPool3d: {
      const auto& s = in[0];
      if (s.size() != 4) fail("an input of C×D×H×W", Shape(s));
      for (int a = 0; a < 3; ++a) {
        if (l.kernel[a] < 1 || l.stride[a] < 1 || l.padding[a] < 0 || l.kernel[a] > 4096 ||
            l.stride[a] > 4096 || l.padding[a] > 4096) {
          fail("kernel and stride in [1, 4096], padding in [0, 4096]",
               "kernel " + std::to_string(l.kernel[a]) + ", stride " + std::to_string(l.stride[a]) +
                   ", padding " + std::to_string(l.padding[a]));
        }
      }
      std::vector<int> out(4);
      out[0] = l.kind == LayerKind::kConv3d ? l.out_channels : s[0];
      for (int a = 0; a < 3; ++a) {
        out[static_cast<std::size_t>(a) + 1] =
            Slide(s[static_cast<std::size_t>(a) + 1], l.kernel[a], l.stride[a], l.padding[a]);
        if (out[static_cast<std::size_t>(a) + 1] < 1) {
          fail("a kernel that fits its input", "kernel " + std::to_string(l.kernel[a]) + " over " +
                                                   std::to_string(s[static_cast<std::size_t>(a) + 1]) +
                                                   " cells (padding " + std::to_string(l.padding[a]) + ")");
        }
      }
      if (l.kind == LayerKind::kConv3d) {
        if (l.out_channels < 1) fail("out_channels >= 1", std::to_string(l.out_channels));
        const std::vector<int> w = {l.out_channels, s[0], l.kernel[0], l.kernel[1], l.kernel[2]};
        if (l.weight.shape() != w) fail("weight " + Shape(w), "weight " + l.weight.ShapeString());
        if (l.bias.size() != 0 && l.bias.shape() != std::vector<int>{l.out_channels}) {
          fail("bias " + std::to_string(l.out_channels), "bias " + l.bias.ShapeString());
        }
      }
      return out;
    }
    case LayerKind::kDense: {
      if (in[0].size() != 1) fail("a flat input (add a flatten layer)", Shape(in[0]));
      if (l.out_features < 1) fail("out_features >= 1", std::to_string(l.out_features));
      const std::vector<int> w = {l.out_features, in[0][0]};
      if (l.weight.shape() != w) fail("weight " + Shape(w), "weight " + l.weight.ShapeString());
      if (l.bias.size() != 0 && l.bias.shape() != std::vector<int>{l.out_features}) {
        fail("bias " + std::to_string(l.out_features), "bias " + l.bias.ShapeString());
      }
      return {l.out_features};
    }
    case LayerKind::kReLU:
    case LayerKind::kLeakyReLU:
    case LayerKind::kSigmoid:
    case LayerKind::kDropout:
      return in[0];
    case LayerKind::kFlatten:
      return {static_cast<int>(Product(in[0]))};
    case LayerKind::kConcat: {
      std::vector<int> out = in[0];
      for (std::size_t i = 1; i < in.size(); ++i) {
        if (in[i].size() != out.size() || !std::equal(in[i].begin() + 1, in[i].end(), out.begin() + 1)) {
          fail("inputs equal in every dimension but the first", Shape(in[0]) + " and " + Shape(in[i]));
        }
        if (static_cast<long long>(out[0]) + in[i][0] > (1LL << 30))
          fail("at most 2^30 concatenated channels", "more");
        out[0] += in[i][0];
      }
      return out;
    }
  }
  fail("a known layer", "kind " + std::to_string(static_cast<int>(l.kind)));
  return {};
}

}  // namespace

long long Elements(const std::vector<int>& shape) {
  constexpr long long kLimit = 1LL << 30;
  long long n = 1;
  for (int d : shape) {
    if (d < 1 || n > kLimit / d) return -1;
    n *= d;
  }
  return n;
}

std::vector<int> OutputShape(const Layer& l, const std::vector<std::vector<int>>& in,
                             const std::string& source) {
  for (const auto& shape : in) {
    if (Elements(shape) < 0) {
      throw ModelError(source, l.name, "inputs of at most 2^30 elements per sample",
                       Tensor::ShapeString(shape));
    }
  }
  const std::vector<int> out = OutputShapeUnchecked(l, in, source);
  if (Elements(out) < 0) {
    throw ModelError(source, l.name, "an output of at most 2^30 elements per sample",
                     Tensor::ShapeString(out));
  }
  return out;
}

// ---------------------------------------------------------------- reference: plain loops, double sums

void RunReference(const Layer& l, const std::vector<const Tensor*>& inputs, Tensor& out) {
  const Tensor& x = *inputs[0];
  const int n = x.dim(0);
  std::vector<std::vector<int>> shapes;
  for (const Tensor* t : inputs) shapes.push_back(SampleShape(*t));
  std::vector<int> os = OutputShape(l, shapes, "RunLayer");
  std::vector<int> full = os;
  full.insert(full.begin(), n);
  out.Resize(full);
  switch (l.kind) {
    case LayerKind::kConv3d:
    case LayerKind::kMaxPool3d: {
      const int C = x.dim(1), D = x.dim(2), H = x.dim(3), W = x.dim(4);
      const int OC = os[0], OD = os[1], OH = os[2], OW = os[3];
      const bool conv = l.kind == LayerKind::kConv3d;
      const int inner_channels = conv ? C : 1;
      for (int b = 0; b < n; ++b) {
        for (int oc = 0; oc < OC; ++oc) {
          for (int oz = 0; oz < OD; ++oz) {
            for (int oy = 0; oy < OH; ++oy) {
              for (int ox = 0; ox < OW; ++ox) {
                double acc =
                    conv ? (l.bias.size() ? static_cast<double>(l.bias[static_cast<std::size_t>(oc)]) : 0.0)
                         : -std::numeric_limits<double>::infinity();
                for (int ci = 0; ci < inner_channels; ++ci) {
                  const int c = conv ? ci : oc;
                  for (int kz = 0; kz < l.kernel[0]; ++kz) {
                    for (int ky = 0; ky < l.kernel[1]; ++ky) {
                      for (int kx = 0; kx < l.kernel[2]; ++kx) {
                        const int iz = oz * l.stride[0] - l.padding[0] + kz;
                        const int iy = oy * l.stride[1] - l.padding[1] + ky;
                        const int ix = ox * l.stride[2] - l.padding[2] + kx;
                        if (iz < 0 || iy < 0 || ix < 0 || iz >= D || iy >= H || ix >= W) continue;
                        const double v =
                            x[(((static_cast<std::size_t>(b) * C + c) * D + iz) * H + iy) * W + ix];
                        if (conv) {
                          acc += v * l.weight[(((static_cast<std::size_t>(oc) * C + ci) * l.kernel[0] + kz) *
                                                   l.kernel[1] +
                                               ky) *
                                                  l.kernel[2] +
                                              kx];
                        } else {
                          acc = std::max(acc, v);
                        }
                      }
                    }
                  }
                }
                out[(((static_cast<std::size_t>(b) * OC + oc) * OD + oz) * OH + oy) * OW + ox] =
                    static_cast<float>(acc);
              }
            }
          }
        }
      }
      return;
    }
    case LayerKind::kDense: {
      const int F = x.dim(1);
      const int O = os[0];
      for (int b = 0; b < n; ++b) {
        for (int o = 0; o < O; ++o) {
          double acc = l.bias.size() ? static_cast<double>(l.bias[static_cast<std::size_t>(o)]) : 0.0;
          for (int i = 0; i < F; ++i) {
            acc += static_cast<double>(l.weight[static_cast<std::size_t>(o) * F + i]) *
                   x[static_cast<std::size_t>(b) * F + i];
          }
          out[static_cast<std::size_t>(b) * O + o] = static_cast<float>(acc);
        }
      }
      return;
    }
    case LayerKind::kReLU:
    case LayerKind::kLeakyReLU:
    case LayerKind::kSigmoid:
    case LayerKind::kDropout:
    case LayerKind::kFlatten:
      for (std::size_t i = 0; i < x.size(); ++i) {
        const double v = x[i];
        double r = v;
        if (l.kind == LayerKind::kReLU) r = v > 0.0 ? v : 0.0;
        if (l.kind == LayerKind::kLeakyReLU) r = v > 0.0 ? v : v * static_cast<double>(l.negative_slope);
        if (l.kind == LayerKind::kSigmoid) r = 1.0 / (1.0 + std::exp(-v));
        out[i] = static_cast<float>(r);
      }
      return;
    case LayerKind::kConcat: {
      const long total = Product(os);
      for (int b = 0; b < n; ++b) {
        long at = 0;
        for (const Tensor* t : inputs) {
          const long part = static_cast<long>(t->size()) / n;
          for (long i = 0; i < part; ++i)
            out[static_cast<std::size_t>(b * total + at + i)] = (*t)[static_cast<std::size_t>(b * part + i)];
          at += part;
        }
      }
      return;
    }
  }
}

// ---------------------------------------------------------------- fast

PackedConv PackConv(const Layer& l, const SimdKernel& kernel) {
  PackedConv p;
  p.oc_block = kernel.oc_block;
  const int cout = l.weight.dim(0);
  p.k = static_cast<int>(l.weight.size() / static_cast<std::size_t>(cout));
  const int blocks = (cout + p.oc_block - 1) / p.oc_block;
  p.weights = Tensor({blocks, p.k, p.oc_block});
  p.bias = Tensor({blocks, p.oc_block});
  for (int co = 0; co < cout; ++co) {
    const int block = co / p.oc_block;
    const int lane = co % p.oc_block;
    for (int k = 0; k < p.k; ++k) {
      p.weights[(static_cast<std::size_t>(block) * p.k + k) * p.oc_block + lane] =
          l.weight[static_cast<std::size_t>(co) * p.k + k];
    }
    if (l.bias.size()) p.bias[static_cast<std::size_t>(co)] = l.bias[static_cast<std::size_t>(co)];
  }
  return p;
}

namespace {

/// The input re-laid so that every (weight index, output row) pair reads a contiguous run: zero-padded on all
/// sides, and along x split into `stride` phases (x = stride·q + r goes to phase r, index q), so input x
/// stride·ox + kx is phase kx % stride at q = ox + kx / stride — consecutive in ox.
struct Relaid {
  const float* data = nullptr;
  int D = 0, H = 0, phases = 1, Q = 0;  ///< per channel: D × H × phases × Q
  long sample = 0;                      ///< floats per sample
};

Relaid Relay(const Layer& l, const Tensor& x, Tensor& buffer, std::vector<int>& to) {
  const int n = x.dim(0), C = x.dim(1), D = x.dim(2), H = x.dim(3), W = x.dim(4);
  Relaid r;
  r.D = D + 2 * l.padding[0];
  r.H = H + 2 * l.padding[1];
  const int Wp = W + 2 * l.padding[2];
  r.phases = l.stride[2];
  r.Q = (Wp + r.phases - 1) / r.phases;
  r.sample = static_cast<long>(C) * r.D * r.H * r.phases * r.Q;
  if (l.padding == std::array<int, 3>{0, 0, 0} && r.phases == 1) {
    r.data = x.data();
    return r;
  }
  buffer.Resize({n, static_cast<int>(r.sample)});
  std::fill(buffer.data(), buffer.data() + buffer.size(), 0.0F);
  // Where each input x lands in its re-laid row (no division in the copy loop).
  to.resize(static_cast<std::size_t>(W));
  for (int xx = 0; xx < W; ++xx) {
    const int xp = xx + l.padding[2];
    to[static_cast<std::size_t>(xx)] = (xp % r.phases) * r.Q + xp / r.phases;
  }
  for (int b = 0; b < n; ++b) {
    for (int c = 0; c < C; ++c) {
      for (int z = 0; z < D; ++z) {
        for (int y = 0; y < H; ++y) {
          const float* src = x.data() + (((static_cast<long>(b) * C + c) * D + z) * H + y) * W;
          float* row =
              buffer.data() + b * r.sample +
              ((static_cast<long>(c) * r.D + z + l.padding[0]) * r.H + y + l.padding[1]) * r.phases * r.Q;
          for (int xx = 0; xx < W; ++xx) row[to[static_cast<std::size_t>(xx)]] = src[xx];
        }
      }
    }
  }
  r.data = buffer.data();
  return r;
}

/// ParallelFor on pool (none: the calling thread), each worker taking one contiguous range of [0, count)
/// instead of every workers-th item: neighbouring items write neighbouring outputs (rows of a few floats),
/// which interleaved workers would share cache lines of. Each item's computation is the same either way.
template <class Fn>
void ForRanges(const vhgrasp::ThreadPool* pool, long long count, Fn&& fn) {
  const int workers = static_cast<int>(std::min<long long>(vhgrasp::detail::Workers(pool), count));
  vhgrasp::detail::ParallelFor(pool, workers, [&](int worker, long long range) {
    const long long end = count * (range + 1) / workers;
    for (long long i = count * range / workers; i < end; ++i) fn(worker, i);
  });
}

/// A direct convolution: every task is one tile (kernels.hpp) — a block of output channels × a run of outputs
/// along x of one output row. No im2col panel: the tile reads the re-laid input where it lies.
void ConvFast(const Layer& l, const Tensor& x, Tensor& out, const PackedConv& packed, const SimdKernel& kern,
              Scratch& scratch, const vhgrasp::ThreadPool* pool, Activation activation,
              float negative_slope) {
  const int n = x.dim(0), C = x.dim(1);
  const int OC = out.dim(1), OD = out.dim(2), OH = out.dim(3), OW = out.dim(4);
  const long P = static_cast<long>(OD) * OH * OW;
  const int kD = l.kernel[0], kH = l.kernel[1], kW = l.kernel[2];
  const Relaid in = Relay(l, x, scratch.relay, scratch.relay_index);
  const long row_stride = static_cast<long>(in.phases) * in.Q;  // one y step in the re-laid input
  std::vector<long>& kernel_offset = scratch.kernel_offset;
  kernel_offset.resize(static_cast<std::size_t>(packed.k));
  for (int ci = 0, k = 0; ci < C; ++ci) {
    for (int kz = 0; kz < kD; ++kz) {
      for (int ky = 0; ky < kH; ++ky) {
        for (int kx = 0; kx < kW; ++kx) {
          kernel_offset[static_cast<std::size_t>(k++)] =
              ((static_cast<long>(ci) * in.D + kz) * in.H + ky) * row_stride +
              static_cast<long>(kx % in.phases) * in.Q + kx / in.phases;
        }
      }
    }
  }
  // Each output row in `pieces` near-equal runs of at most max_positions outputs.
  const int pieces = (OW + kern.max_positions - 1) / kern.max_positions;
  const int blocks = (OC + packed.oc_block - 1) / packed.oc_block;
  const long long tasks = static_cast<long long>(n) * blocks * OD * OH * pieces;
  ForRanges(pool, tasks, [&](int, long long task) {
    const int piece = static_cast<int>(task % pieces);
    long long rest = task / pieces;
    const int oy = static_cast<int>(rest % OH);
    rest /= OH;
    const int oz = static_cast<int>(rest % OD);
    rest /= OD;
    const int block = static_cast<int>(rest % blocks);
    const int b = static_cast<int>(rest / blocks);
    const int ox = piece * (OW / pieces) + std::min(piece, OW % pieces);
    const int positions = OW / pieces + (piece < OW % pieces ? 1 : 0);
    const int c0 = block * packed.oc_block;
    ConvTile t;
    t.k = packed.k;
    t.in = in.data + b * in.sample +
           (static_cast<long>(oz) * l.stride[0] * in.H + static_cast<long>(oy) * l.stride[1]) * row_stride +
           ox;
    t.offset = kernel_offset.data();
    t.weights = packed.weights.data() + static_cast<std::size_t>(block) * packed.k * packed.oc_block;
    t.bias = packed.bias.data() + static_cast<std::size_t>(block) * packed.oc_block;
    t.out = out.data() + (static_cast<long>(b) * OC + c0) * P + (static_cast<long>(oz) * OH + oy) * OW + ox;
    t.channel_stride = P;
    t.channels = std::min(packed.oc_block, OC - c0);
    t.activation = activation;
    t.negative_slope = negative_slope;
    kern.conv_tile[positions](t);
  });
}

/// pool for a loop of `work` elementary steps when it is worth spreading over the pool's threads (woken in
/// about a microsecond: from a few tens of microseconds of work), else none.
const vhgrasp::ThreadPool* WorthThreads(const vhgrasp::ThreadPool* pool, long long work) {
  return work >= (1LL << 15) ? pool : nullptr;
}

void PoolFast(const Layer& l, const Tensor& x, Tensor& out, const vhgrasp::ThreadPool* pool) {
  const int n = x.dim(0), C = x.dim(1), D = x.dim(2), H = x.dim(3), W = x.dim(4);
  const int OD = out.dim(2), OH = out.dim(3), OW = out.dim(4);
  constexpr int kRow = 1024;  // rows up to this long take the two-stage path
  const long long elements = static_cast<long long>(n) * C * D * H * W;
  vhgrasp::detail::ParallelFor(
      WorthThreads(pool, elements), static_cast<long long>(n) * C, [&](int, long long plane) {
        const float* in = x.data() + plane * D * H * W;
        float* o = out.data() + plane * OD * OH * OW;
        alignas(64) float row_max[kRow];
        for (int oz = 0; oz < OD; ++oz) {
          const int z0 = oz * l.stride[0] - l.padding[0];
          const int z_begin = std::max(z0, 0), z_end = std::min(z0 + l.kernel[0], D);
          for (int oy = 0; oy < OH; ++oy, o += OW) {
            const int y0 = oy * l.stride[1] - l.padding[1];
            const int y_begin = std::max(y0, 0), y_end = std::min(y0 + l.kernel[1], H);
            if (W <= kRow) {
              // The window's rows reduced element-wise first (vectorizable), then along x.
              std::fill(row_max, row_max + W, -std::numeric_limits<float>::infinity());
              for (int z = z_begin; z < z_end; ++z) {
                for (int y = y_begin; y < y_end; ++y) {
                  const float* row = in + (static_cast<long>(z) * H + y) * W;
                  for (int xx = 0; xx < W; ++xx) {
                    // Through a value, not std::max's reference: GCC made that a branch around a store.
                    const float v = row[xx];
                    const float m = row_max[xx];
                    row_max[xx] = v > m ? v : m;
                  }
                }
              }
              for (int ox = 0; ox < OW; ++ox) {
                const int x0 = ox * l.stride[2] - l.padding[2];
                float m = -std::numeric_limits<float>::infinity();
                for (int xx = std::max(x0, 0); xx < std::min(x0 + l.kernel[2], W); ++xx)
                  m = std::max(m, row_max[xx]);
                o[ox] = m;
              }
              continue;
            }
            for (int ox = 0; ox < OW; ++ox) {
              const int x0 = ox * l.stride[2] - l.padding[2];
              float m = -std::numeric_limits<float>::infinity();
              for (int z = z_begin; z < z_end; ++z) {
                for (int y = y_begin; y < y_end; ++y) {
                  const float* row = in + (static_cast<long>(z) * H + y) * W;
                  for (int xx = std::max(x0, 0); xx < std::min(x0 + l.kernel[2], W); ++xx)
                    m = std::max(m, row[xx]);
                }
              }
              o[ox] = m;
            }
          }
        }
      });
}

}  // namespace

void RunFast(const Layer& l, const std::vector<const Tensor*>& inputs, Tensor& out, const PackedConv* packed,
             const SimdKernel& kernel, Scratch& scratch, const vhgrasp::ThreadPool* pool,
             Activation activation, float negative_slope) {
  const Tensor& x = *inputs[0];
  const int n = x.dim(0);
  std::vector<int>& full = scratch.shape;
  full.assign(l.output_shape.begin(), l.output_shape.end());
  if (full.empty()) {
    std::vector<std::vector<int>> shapes;
    for (const Tensor* t : inputs) shapes.push_back(SampleShape(*t));
    full = OutputShape(l, shapes, "RunLayer");
  }
  full.insert(full.begin(), n);
  out.Resize(full);
  const std::size_t size = x.size();
  const float* in = x.data();
  float* o = out.data();
  if (activation != Activation::kNone && l.kind != LayerKind::kConv3d)
    throw InvalidArgument("RunFast: only a conv3d layer applies a fused activation");
  switch (l.kind) {
    case LayerKind::kConv3d: {
      if (packed == nullptr) throw InvalidArgument("RunFast: conv3d needs packed weights");
      ConvFast(l, x, out, *packed, kernel, scratch, pool, activation, negative_slope);
      return;
    }
    case LayerKind::kMaxPool3d:
      PoolFast(l, x, out, pool);
      return;
    case LayerKind::kDense: {
      const int F = x.dim(1);
      const int O = l.out_features;
      // Tiles of dense_rows weight rows × dense_samples samples. A task is one block of rows for a group of
      // up to kGroup samples, the row blocks of a group consecutive: the group's inputs (27 KB per sample for
      // the design network's first dense layer) stay in the cache while the weights (3.5 MB) stream past once
      // per group.
      constexpr int kGroup = 16;
      const int rows = kernel.dense_rows, samples = kernel.dense_samples;
      const long long row_blocks = (O + rows - 1) / rows;
      const long long groups = (n + kGroup - 1) / kGroup;
      const long long macs = static_cast<long long>(n) * O * F;
      ForRanges(WorthThreads(pool, macs / 2), row_blocks * groups, [&](int, long long task) {
        const int r0 = static_cast<int>(task % row_blocks) * rows;
        const int s_begin = static_cast<int>(task / row_blocks) * kGroup;
        const int s_end = std::min(n, s_begin + kGroup);
        const int r = std::min(rows, O - r0);
        for (int s0 = s_begin; s0 < s_end; s0 += samples) {
          DenseTile t;
          t.n = F;
          t.weights = l.weight.data() + static_cast<std::size_t>(r0) * F;
          t.weight_stride = F;
          t.in = in + static_cast<std::size_t>(s0) * F;
          t.in_stride = F;
          t.bias = l.bias.size() ? l.bias.data() + r0 : nullptr;
          t.out = o + static_cast<std::size_t>(s0) * O + r0;
          t.out_stride = O;
          kernel.dense_tile[r][std::min(samples, s_end - s0)](t);
        }
      });
      return;
    }
    case LayerKind::kReLU:
      for (std::size_t i = 0; i < size; ++i) o[i] = in[i] > 0.0F ? in[i] : 0.0F;
      return;
    case LayerKind::kLeakyReLU:
      for (std::size_t i = 0; i < size; ++i) o[i] = in[i] > 0.0F ? in[i] : in[i] * l.negative_slope;
      return;
    case LayerKind::kSigmoid:
      for (std::size_t i = 0; i < size; ++i) o[i] = 1.0F / (1.0F + std::exp(-in[i]));
      return;
    case LayerKind::kDropout:
    case LayerKind::kFlatten:
      std::copy(in, in + size, o);
      return;
    case LayerKind::kConcat: {
      const std::size_t total = out.size() / static_cast<std::size_t>(n);
      for (int b = 0; b < n; ++b) {
        std::size_t at = 0;
        for (const Tensor* t : inputs) {
          const std::size_t part = t->size() / static_cast<std::size_t>(n);
          std::copy(t->data() + b * part, t->data() + (b + 1) * part, o + b * total + at);
          at += part;
        }
      }
      return;
    }
  }
}

}  // namespace vhgrasp::nn::detail
