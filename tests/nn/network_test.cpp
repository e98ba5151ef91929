#include "vhgrasp/nn/network.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "design_network.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::nn {
namespace {

using testing::ExpectThrowWith;
using testing::RandomTensor;

/// max |a − b| / max |b|.
double RelativeError(const Tensor& a, const Tensor& b) {
  EXPECT_EQ(a.shape(), b.shape());
  double diff = 0.0;
  double scale = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    diff = std::max(diff, std::abs(static_cast<double>(a[i]) - b[i]));
    scale = std::max(scale, std::abs(static_cast<double>(b[i])));
  }
  return diff / std::max(scale, 1e-30);
}

TEST(Nn, ReferenceConvolutionMatchesAHandComputedCase) {
  // A 1×3×3×3 input counting 0..26, a 2×2×2 kernel of ones, bias 0.5, stride 1: each output is the sum of its
  // window plus 0.5; with padding 1 the corner output holds only input 0.
  Layer l;
  l.name = "c";
  l.kind = LayerKind::kConv3d;
  l.inputs = {"x"};
  l.kernel = {2, 2, 2};
  l.out_channels = 1;
  l.weight = Tensor({1, 1, 2, 2, 2});
  for (std::size_t i = 0; i < 8; ++i) l.weight[i] = 1.0F;
  l.bias = Tensor({1});
  l.bias[0] = 0.5F;
  Tensor x({1, 1, 3, 3, 3});
  for (std::size_t i = 0; i < 27; ++i) x[i] = static_cast<float>(i);
  Tensor out;
  RunLayer(l, {&x}, out, Path::kReference);
  ASSERT_EQ(out.shape(), (std::vector<int>{1, 1, 2, 2, 2}));
  EXPECT_FLOAT_EQ(out[0], 0 + 1 + 3 + 4 + 9 + 10 + 12 + 13 + 0.5F);
  EXPECT_FLOAT_EQ(out[7], 13 + 14 + 16 + 17 + 22 + 23 + 25 + 26 + 0.5F);
  l.padding = {1, 1, 1};
  RunLayer(l, {&x}, out, Path::kReference);
  ASSERT_EQ(out.shape(), (std::vector<int>{1, 1, 4, 4, 4}));
  EXPECT_FLOAT_EQ(out[0], 0.5F);
  EXPECT_FLOAT_EQ(out[63], 26.5F);
  Tensor fast;
  RunLayer(l, {&x}, fast, Path::kFast);
  EXPECT_LE(RelativeError(fast, out), 1e-6);
}

TEST(Nn, FastConvolutionMatchesTheReferenceOnRandomShapes) {
  Rng rng(5);
  for (int trial = 0; trial < 24; ++trial) {
    Layer l;
    l.name = "conv";
    l.kind = LayerKind::kConv3d;
    l.inputs = {"x"};
    const int cin = static_cast<int>(rng.UniformInt(1, 5));
    l.out_channels = static_cast<int>(rng.UniformInt(1, 19));  // not a multiple of any micro-kernel's rows
    for (int a = 0; a < 3; ++a) {
      l.kernel[a] = static_cast<int>(rng.UniformInt(1, 4));
      l.stride[a] = static_cast<int>(rng.UniformInt(1, 3));
      l.padding[a] = trial % 3 == 0 ? static_cast<int>(rng.UniformInt(0, 2)) : 0;
    }
    const int n = static_cast<int>(rng.UniformInt(1, 3));
    std::vector<int> shape = {n, cin};
    for (int a = 0; a < 3; ++a) shape.push_back(l.kernel[a] + static_cast<int>(rng.UniformInt(0, 12)));
    l.weight = RandomTensor({l.out_channels, cin, l.kernel[0], l.kernel[1], l.kernel[2]}, rng);
    if (trial % 4 != 1) l.bias = RandomTensor({l.out_channels}, rng);
    const Tensor x = RandomTensor(shape, rng);
    Tensor ref;
    Tensor fast;
    RunLayer(l, {&x}, ref, Path::kReference);
    RunLayer(l, {&x}, fast, Path::kFast);
    EXPECT_LE(RelativeError(fast, ref), 1e-4)
        << "trial " << trial << ": input " << x.ShapeString() << ", output " << ref.ShapeString();
  }
}

TEST(Nn, FastPoolDenseAndElementwiseLayersMatchTheReference) {
  Rng rng(6);
  const Tensor volume = RandomTensor({2, 3, 7, 6, 5}, rng);
  for (int k : {1, 2, 3}) {
    Layer pool = testing::Simple("pool", LayerKind::kMaxPool3d, {"x"});
    pool.kernel = {k, k, k};
    pool.stride = {k, 2, 1};
    pool.padding = {0, k > 1 ? 1 : 0, 0};
    Tensor ref;
    Tensor fast;
    RunLayer(pool, {&volume}, ref, Path::kReference);
    RunLayer(pool, {&volume}, fast, Path::kFast);
    EXPECT_EQ(RelativeError(fast, ref), 0.0) << "kernel " << k;
  }
  for (int f : {1, 7, 64, 333}) {
    const Tensor x = RandomTensor({3, f}, rng);
    const Layer dense = testing::Dense("fc", "x", f, 17, rng);
    Tensor ref;
    RunLayer(dense, {&x}, ref, Path::kReference);
    for (const std::string_view simd : AvailableSimdLevels()) {
      Tensor fast;
      RunLayer(dense, {&x}, fast, Path::kFast, simd);
      EXPECT_LE(RelativeError(fast, ref), 1e-5) << simd << ", " << f << " features";
    }
  }
  for (LayerKind kind : {LayerKind::kReLU, LayerKind::kLeakyReLU, LayerKind::kSigmoid, LayerKind::kDropout,
                         LayerKind::kFlatten}) {
    Layer l = testing::Simple("e", kind, {"x"});
    l.negative_slope = 0.2F;
    Tensor ref;
    Tensor fast;
    RunLayer(l, {&volume}, ref, Path::kReference);
    RunLayer(l, {&volume}, fast, Path::kFast);
    EXPECT_LE(RelativeError(fast, ref), 1e-6) << ToString(kind);
    if (kind == LayerKind::kLeakyReLU) {
      for (std::size_t i = 0; i < volume.size(); ++i) {
        ASSERT_FLOAT_EQ(ref[i], volume[i] > 0 ? volume[i] : 0.2F * volume[i]);
      }
    }
  }
  const Tensor a = RandomTensor({2, 5}, rng);
  const Tensor b = RandomTensor({2, 3}, rng);
  const Layer cat = testing::Simple("cat", LayerKind::kConcat, {"a", "b"});
  Tensor ref;
  Tensor fast;
  RunLayer(cat, {&a, &b}, ref, Path::kReference);
  RunLayer(cat, {&a, &b}, fast, Path::kFast);
  ASSERT_EQ(ref.shape(), (std::vector<int>{2, 8}));
  EXPECT_EQ(RelativeError(fast, ref), 0.0);
  EXPECT_EQ(ref[8 + 5], b[3]);  // sample 1 starts with a's 5 values, then b's
}

TEST(Nn, EveryInstructionSetIsListedAndAnUnknownOneIsRefused) {
  const auto levels = AvailableSimdLevels();
  ASSERT_FALSE(levels.empty());
  EXPECT_EQ(levels.front(), SimdLevel());
  EXPECT_EQ(levels.back(), "portable");
  Layer relu = testing::Simple("r", LayerKind::kReLU, {"x"});
  Tensor x({1, 2});
  Tensor out;
  ExpectThrowWith<InvalidArgument>([&] { RunLayer(relu, {&x}, out, Path::kFast, "sse9"); },
                                   {"'sse9' is not available"});
}

TEST(Nn, DesignNetworkRunsFastAsTheReferenceWhateverTheThreads) {
  const Network net = testing::DesignNetwork(1);
  EXPECT_EQ(net.MultiplyAdds(), 70'642'048);  // design §5: 70.6 M per grasp
  EXPECT_EQ(net.output_shape(), (std::vector<int>{1}));
  Rng rng(2);
  const Tensor voxels = RandomTensor({3, 2, 32, 32, 32}, rng);
  const Tensor pose = RandomTensor({3, 12}, rng);
  Workspace ws;
  Tensor ref;
  Tensor one;
  Tensor two;
  net.Run({&voxels, &pose}, ref, ws, {Path::kReference, 1});
  net.Run({&voxels, &pose}, one, ws, {Path::kFast, 1});
  net.Run({&voxels, &pose}, two, ws, {Path::kFast, 2});
  ASSERT_EQ(ref.shape(), (std::vector<int>{3, 1}));
  EXPECT_LE(RelativeError(one, ref), 1e-4);
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i], two[i]);  // bit for bit
    EXPECT_GT(ref[i], 0.0F);
    EXPECT_LT(ref[i], 1.0F);
  }
  // The workspace keeps its buffers: a second call of the same size allocates nothing new.
  const std::size_t before = ws.allocated_bytes();
  EXPECT_GT(before, 3u * 32 * 14 * 14 * 14 * sizeof(float));
  net.Run({&voxels, &pose}, one, ws);
  EXPECT_EQ(ws.allocated_bytes(), before);
}

}  // namespace
}  // namespace vhgrasp::nn
