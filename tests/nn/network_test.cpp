#include "vhgrasp/nn/network.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "design_network.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::nn {
namespace {

/// The pool for a worker count in these tests: none for 1, one shared pool of 2.
const ThreadPool* Workers(int threads) {
  static const ThreadPool two(2);
  return threads > 1 ? &two : nullptr;
}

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
  // Every instruction set's tiles: output channels across several blocks and not a multiple of one (blocks
  // are 8, 16 or 32 channels), output rows longer than one tile (6 or 14 positions), strides and padding.
  Rng rng(5);
  for (const std::string_view simd : AvailableSimdLevels()) {
    for (int trial = 0; trial < 24; ++trial) {
      Layer l;
      l.name = "conv";
      l.kind = LayerKind::kConv3d;
      l.inputs = {"x"};
      const int cin = static_cast<int>(rng.UniformInt(1, 5));
      l.out_channels = static_cast<int>(rng.UniformInt(1, trial % 2 == 0 ? 19 : 71));
      for (int a = 0; a < 3; ++a) {
        l.kernel[a] = static_cast<int>(rng.UniformInt(1, 4));
        l.stride[a] = static_cast<int>(rng.UniformInt(1, 3));
        l.padding[a] = trial % 3 == 0 ? static_cast<int>(rng.UniformInt(0, 2)) : 0;
      }
      const int n = static_cast<int>(rng.UniformInt(1, 3));
      std::vector<int> shape = {n, cin};
      for (int a = 0; a < 3; ++a) shape.push_back(l.kernel[a] + static_cast<int>(rng.UniformInt(0, 12)));
      if (trial % 4 == 2) shape[4] = l.kernel[2] + static_cast<int>(rng.UniformInt(15, 40));  // long rows
      l.weight = RandomTensor({l.out_channels, cin, l.kernel[0], l.kernel[1], l.kernel[2]}, rng);
      if (trial % 4 != 1) l.bias = RandomTensor({l.out_channels}, rng);
      const Tensor x = RandomTensor(shape, rng);
      Tensor ref;
      Tensor fast;
      RunLayer(l, {&x}, ref, Path::kReference);
      RunLayer(l, {&x}, fast, Path::kFast, simd);
      EXPECT_LE(RelativeError(fast, ref), 1e-4)
          << simd << " trial " << trial << ": input " << x.ShapeString() << ", output " << ref.ShapeString();
    }
  }
}

/// A network of `layers` on one input "x" of the given per-sample shape.
Network OneInputNetwork(std::vector<Layer> layers, std::vector<int> shape, const std::string& output) {
  std::vector<InputSpec> in(1);
  in[0].name = "x";
  in[0].shape = std::move(shape);
  return Network::Build(std::move(in), std::move(layers), output);
}

TEST(Nn, ASamplesResultDoesNotDependOnItsBatch) {
  // conv → relu → pool → flatten → dense (37 outputs, the network's output, so no sigmoid rounds differences
  // away): 19 samples in one batch (a partial group of 16, partial dense tiles of rows and samples) against
  // each alone, bit for bit, on 1 and 2 threads.
  Rng rng(12);
  std::vector<Layer> l;
  l.push_back(testing::Conv("conv", "x", 2, 8, 3, 1, rng));
  l.push_back(testing::Simple("relu", LayerKind::kReLU, {"conv"}));
  Layer pool = testing::Simple("pool", LayerKind::kMaxPool3d, {"relu"});
  pool.kernel = {2, 2, 2};
  pool.stride = {2, 2, 2};
  l.push_back(pool);
  l.push_back(testing::Simple("flat", LayerKind::kFlatten, {"pool"}));
  l.push_back(testing::Dense("fc", "flat", 8 * 4 * 4 * 4, 37, rng));
  const Network net = OneInputNetwork(std::move(l), {2, 10, 10, 10}, "fc");
  const Tensor x = RandomTensor({19, 2, 10, 10, 10}, rng);
  Workspace ws;
  for (const int threads : {1, 2}) {
    Tensor many;
    net.Run({&x}, many, ws, {Path::kFast, Workers(threads)});
    for (int b = 0; b < 19; ++b) {
      Tensor one({1, 2, 10, 10, 10});
      std::copy(x.data() + b * one.size(), x.data() + (b + 1) * one.size(), one.data());
      Tensor alone;
      net.Run({&one}, alone, ws, {Path::kFast, Workers(1)});
      for (int o = 0; o < 37; ++o) {
        ASSERT_EQ(alone[static_cast<std::size_t>(o)], many[static_cast<std::size_t>(b * 37 + o)])
            << "sample " << b << ", output " << o << ", " << threads << " threads";
      }
    }
  }
}

TEST(Nn, ActivationsFusedIntoConvolutionsMatchTheReference) {
  // conv a → leaky relu (fused); conv b → relu, where b is also read by a concat (not fused); conv c → relu
  // → the output, c → relu fused. Fast and reference agree, and so does the fast path with one sample.
  Rng rng(8);
  std::vector<Layer> l;
  l.push_back(testing::Conv("a", "x", 2, 6, 3, 1, rng));
  Layer leaky = testing::Simple("leaky", LayerKind::kLeakyReLU, {"a"});
  leaky.negative_slope = 0.2F;
  l.push_back(leaky);
  l.push_back(testing::Conv("b", "leaky", 6, 5, 2, 1, rng));
  l.push_back(testing::Simple("rb", LayerKind::kReLU, {"b"}));
  l.push_back(testing::Simple("cat", LayerKind::kConcat, {"b", "rb"}));
  l.push_back(testing::Conv("c", "cat", 10, 3, 2, 1, rng));
  l.push_back(testing::Simple("out", LayerKind::kReLU, {"c"}));
  const Network net = OneInputNetwork(std::move(l), {2, 9, 8, 7}, "out");
  const Tensor x = RandomTensor({3, 2, 9, 8, 7}, rng);
  Workspace ws;
  Tensor ref;
  Tensor fast;
  net.Run({&x}, ref, ws, {Path::kReference, Workers(1)});
  net.Run({&x}, fast, ws, {Path::kFast, Workers(2)});
  EXPECT_LE(RelativeError(fast, ref), 1e-4);
  std::size_t negative = 0;
  for (std::size_t i = 0; i < ref.size(); ++i) negative += ref[i] == 0.0F ? 1 : 0;
  EXPECT_GT(negative, ref.size() / 10);  // the output's ReLU did cut
  const Tensor one = RandomTensor({1, 2, 9, 8, 7}, rng);
  net.Run({&one}, ref, ws, {Path::kReference, Workers(1)});
  net.Run({&one}, fast, ws, {Path::kFast, Workers(2)});
  EXPECT_LE(RelativeError(fast, ref), 1e-4);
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
  {
    // Rows longer than the fast pooling's row buffer (1024) take its one-stage path.
    const Tensor long_rows = RandomTensor({1, 2, 3, 2, 1030}, rng);
    Layer pool = testing::Simple("pool", LayerKind::kMaxPool3d, {"x"});
    pool.kernel = {2, 2, 3};
    pool.stride = {1, 2, 2};
    pool.padding = {1, 1, 1};
    Tensor ref;
    Tensor fast;
    RunLayer(pool, {&long_rows}, ref, Path::kReference);
    RunLayer(pool, {&long_rows}, fast, Path::kFast);
    EXPECT_EQ(RelativeError(fast, ref), 0.0);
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
  net.Run({&voxels, &pose}, ref, ws, {Path::kReference, Workers(1)});
  net.Run({&voxels, &pose}, one, ws, {Path::kFast, Workers(1)});
  net.Run({&voxels, &pose}, two, ws, {Path::kFast, Workers(2)});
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

namespace vhgrasp::nn {
namespace {

/// A small valid model: conv → relu → flatten → dense → sigmoid on a 1×4×4×4 input.
Network Small() {
  Rng rng(9);
  std::vector<Layer> l;
  l.push_back(testing::Conv("conv", "x", 1, 3, 2, 1, rng));
  l.push_back(testing::Simple("relu", LayerKind::kReLU, {"conv"}));
  l.push_back(testing::Simple("flat", LayerKind::kFlatten, {"relu"}));
  l.push_back(testing::Dense("fc", "flat", 81, 2, rng));
  l.push_back(testing::Simple("out", LayerKind::kSigmoid, {"fc"}));
  std::vector<InputSpec> in(1);
  in[0].name = "x";
  in[0].shape = {1, 4, 4, 4};
  in[0].mean = {0.5F};
  in[0].std = {2.0F};
  return Network::Build(std::move(in), std::move(l), "out", R"({"data": "test"})");
}

std::string Header(const std::string& bytes) {
  std::uint64_t length = 0;
  std::memcpy(&length, bytes.data() + 8, 8);
  return bytes.substr(16, length);
}

/// The bytes of a model whose header is replaced.
std::string WithHeader(const std::string& bytes, const std::string& header) {
  std::uint64_t old = 0;
  std::memcpy(&old, bytes.data() + 8, 8);
  std::string out = bytes.substr(0, 8);
  const std::uint64_t length = header.size();
  out.append(reinterpret_cast<const char*>(&length), 8);
  return out + header + bytes.substr(16 + old);
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(Vgnn, RoundTripsAModelAndItsOutputs) {
  const Network net = Small();
  testing::TempDir dir;
  net.Save(dir / "small.vgnn");
  const Network back = Network::Load(dir / "small.vgnn");
  EXPECT_EQ(back.ToBytes(), net.ToBytes());
  EXPECT_EQ(back.provenance_json(), R"({"data":"test"})");
  ASSERT_EQ(back.inputs().size(), 1U);
  EXPECT_EQ(back.inputs()[0].mean, std::vector<float>{0.5F});
  Rng rng(1);
  const Tensor x = RandomTensor({4, 1, 4, 4, 4}, rng);
  Workspace ws;
  Tensor a;
  Tensor b;
  net.Run({&x}, a, ws);
  back.Run({&x}, b, ws);
  EXPECT_EQ(RelativeError(a, b), 0.0);
  // Normalization is applied: the same as running the un-normalized graph on (x − 0.5) / 2.
  Tensor shifted = x;
  for (std::size_t i = 0; i < shifted.size(); ++i) shifted[i] = (x[i] - 0.5F) / 2.0F;
  std::vector<Layer> layers = net.layers();
  std::vector<InputSpec> plain = net.inputs();
  plain[0].mean.clear();
  plain[0].std.clear();
  const Network raw = Network::Build(plain, layers, "out");
  Tensor c;
  raw.Run({&shifted}, c, ws);
  EXPECT_LE(RelativeError(a, c), 1e-6);
}

TEST(Vgnn, EveryMismatchIsAModelErrorNamingTheLayer) {
  const std::string good = Small().ToBytes();
  const std::string header = Header(good);
  const auto expect = [](const std::string& bytes, std::initializer_list<std::string> fragments) {
    ExpectThrowWith<ModelError>([&] { Network::FromBytes(bytes, "m.vgnn"); }, fragments);
  };
  expect("VGN", {"m.vgnn: layer '(file)'", "at least 16 bytes", "3 bytes"});
  expect("XGNN" + good.substr(4), {"magic \"VGNN\"", "found \"XGNN\""});
  std::string v2 = good;
  v2[4] = 2;
  expect(v2, {"expected version 1, found version 2"});
  expect(good.substr(0, 40), {"layer '(header)'", "the file is truncated"});
  expect(WithHeader(good, "{not json"), {"layer '(header)'", "a JSON header"});
  expect(WithHeader(good, Replace(header, R"("type":"relu")", R"("type":"swish")")),
         {"layer 'relu'", "a layer type of conv3d", "found 'swish'"});
  expect(WithHeader(good, Replace(header, R"("inputs":["conv"])", R"("inputs":["nope"])")),
         {"layer 'relu'", "found 'nope'"});
  expect(WithHeader(good, Replace(header, R"("out_features":2)", R"("out_features":3)")),
         {"layer 'fc'", "expected weight 3×81 = 243 floats, found 164 (the file ends)"});
  expect(WithHeader(good, Replace(header, R"("out_channels":3)", R"("out_channels":4)")),
         {"layer 'fc'", "expected weight 2×108 = 216 floats, found 155 (the file ends)"});
  expect(good.substr(0, good.size() - 12), {"layer 'fc'", "expected weight 2×81 = 162 floats, found 161"});
  expect(good.substr(0, good.size() - 4),
         {"layer 'fc'", "expected bias 2 = 2 floats, found 1 (the file ends)"});
  expect(good + "junk", {"layer '(file)'", "(4 trailing bytes)"});
  // Found by the fuzzer: a number too large for a double threw nlohmann's out_of_range, not a ModelError.
  expect(WithHeader(good, Replace(header, R"("out_features":2)", R"("out_features":3e999)")),
         {"layer '(header)'", "a JSON header", "number overflow"});
  expect(WithHeader(good, Replace(header, R"("out_features":2)", R"("out_features":"two")")),
         {"layer 'fc'", "an integer 'out_features'"});
  expect(WithHeader(good, Replace(header, R"("kernel":[2,2,2])", R"("kernel":[5,5,5])")),
         {"layer 'conv'", "expected weight 3×1×5×5×5 = 375 floats, found 191"});
  std::string nan = good;
  const float bad = std::nanf("");
  std::memcpy(nan.data() + 16 + header.size() + 4 * 5, &bad, 4);
  expect(nan, {"layer 'conv'", "expected finite weights, found weight[5] = nan"});
  std::string inf = good;
  const float huge = std::numeric_limits<float>::infinity();
  std::memcpy(inf.data() + inf.size() - 4, &huge, 4);
  expect(inf, {"layer 'fc'", "bias[1] = inf"});
  ExpectThrowWith<IoError>([] { Network::Load("/no/such/model.vgnn"); }, {"no such file"});
  // Sizes from the header are checked against the bytes left before anything is allocated: these took 9.8 GB
  // or ended in bad_alloc.
  expect(WithHeader(good, Replace(header, R"("out_channels":3)", R"("out_channels":10000000)")),
         {"layer 'conv'", "expected weight 10000000×1×2×2×2 = 8e+07 floats", "(the file ends)"});
  expect(WithHeader(good, Replace(header, R"("kernel":[2,2,2])", R"("kernel":[1000,1000,1000])")),
         {"layer 'conv'", "= 3e+09 floats", "(the file ends)"});
  expect(WithHeader(good, Replace(header, R"("out_features":2)", R"("out_features":1000000000)")),
         {"layer 'fc'", "= 8.1e+10 floats", "(the file ends)"});
}

TEST(Vgnn, GraphErrorsNameTheLayer) {
  Rng rng(3);
  std::vector<InputSpec> in(1);
  in[0].name = "x";
  in[0].shape = {1, 3, 3, 3};
  std::vector<Layer> big = {testing::Conv("c", "x", 1, 2, 5, 1, rng)};
  ExpectThrowWith<ModelError>([&] { Network::Build(in, big, "c"); },
                              {"layer 'c'", "a kernel that fits its input", "kernel 5 over 3 cells"});
  std::vector<Layer> dense = {testing::Dense("d", "x", 27, 2, rng)};
  ExpectThrowWith<ModelError>([&] { Network::Build(in, dense, "d"); }, {"layer 'd'", "a flat input"});
  std::vector<Layer> drop = {testing::Simple("d", LayerKind::kDropout, {"x"})};
  drop[0].dropout_p = 2.0F;
  ExpectThrowWith<ModelError>([&] { Network::Build(in, drop, "d"); },
                              {"layer 'd'", "dropout p in [0, 1)", "found 2"});
  std::vector<Layer> leaky = {testing::Simple("l", LayerKind::kLeakyReLU, {"x"})};
  leaky[0].negative_slope = std::numeric_limits<float>::infinity();
  ExpectThrowWith<ModelError>([&] { Network::Build(in, leaky, "l"); },
                              {"layer 'l'", "finite negative_slope"});
  std::vector<Layer> ok = {testing::Simple("r", LayerKind::kReLU, {"x"})};
  ExpectThrowWith<ModelError>([&] { Network::Build(in, ok, "zzz"); }, {"an output naming a layer", "'zzz'"});
  const Network net = Network::Build(in, ok, "r");
  Tensor wrong({2, 1, 3, 3, 4});
  Tensor out;
  Workspace ws;
  ExpectThrowWith<InvalidArgument>([&] { net.Run({&wrong}, out, ws); },
                                   {"input 'x' must be N×1×3×3×3", "found 2×1×3×3×4"});
}

}  // namespace
}  // namespace vhgrasp::nn
