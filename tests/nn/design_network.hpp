#pragma once
// The design §5 network (VoxNet-like voxel branch + pose branch) with seeded random weights, built in code.

#include <cmath>
#include <string>

#include "vhgrasp/core/random.hpp"
#include "vhgrasp/nn/network.hpp"

namespace vhgrasp::testing {

inline nn::Tensor RandomTensor(std::vector<int> shape, Rng& rng, double scale = 1.0) {
  nn::Tensor t(std::move(shape));
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = static_cast<float>(rng.Uniform(-scale, scale));
  return t;
}

inline nn::Layer Conv(const std::string& name, const std::string& in, int cin, int cout, int k, int stride,
                      Rng& rng) {
  nn::Layer l;
  l.name = name;
  l.kind = nn::LayerKind::kConv3d;
  l.inputs = {in};
  l.kernel = {k, k, k};
  l.stride = {stride, stride, stride};
  l.out_channels = cout;
  const double s = 1.0 / std::sqrt(cin * k * k * k);  // PyTorch's default init range
  l.weight = RandomTensor({cout, cin, k, k, k}, rng, s);
  l.bias = RandomTensor({cout}, rng, s);
  return l;
}

inline nn::Layer Dense(const std::string& name, const std::string& in, int fin, int fout, Rng& rng) {
  nn::Layer l;
  l.name = name;
  l.kind = nn::LayerKind::kDense;
  l.inputs = {in};
  l.out_features = fout;
  const double s = 1.0 / std::sqrt(fin);
  l.weight = RandomTensor({fout, fin}, rng, s);
  l.bias = RandomTensor({fout}, rng, s);
  return l;
}

inline nn::Layer Simple(const std::string& name, nn::LayerKind kind, std::vector<std::string> in) {
  nn::Layer l;
  l.name = name;
  l.kind = kind;
  l.inputs = std::move(in);
  if (kind == nn::LayerKind::kMaxPool3d) l.kernel = l.stride = {2, 2, 2};
  return l;
}

/// conv(5, s2, 32) → ReLU → conv(3, 1, 32) → ReLU → maxpool 2 → FC 128 (ReLU); pose FC 64 → FC 64 (ReLU);
/// concat → FC 128 → ReLU → dropout → FC 1 → sigmoid.
inline nn::Network DesignNetwork(std::uint64_t seed) {
  Rng rng(seed);
  using K = nn::LayerKind;
  std::vector<nn::Layer> l;
  l.push_back(Conv("conv1", "voxels", 2, 32, 5, 2, rng));
  l.push_back(Simple("relu1", K::kReLU, {"conv1"}));
  l.push_back(Conv("conv2", "relu1", 32, 32, 3, 1, rng));
  l.push_back(Simple("relu2", K::kReLU, {"conv2"}));
  l.push_back(Simple("pool", K::kMaxPool3d, {"relu2"}));
  l.push_back(Simple("flat", K::kFlatten, {"pool"}));
  l.push_back(Dense("fc_voxels", "flat", 6912, 128, rng));
  l.push_back(Simple("relu3", K::kReLU, {"fc_voxels"}));
  l.push_back(Dense("fc_pose1", "pose", 12, 64, rng));
  l.push_back(Simple("relu4", K::kReLU, {"fc_pose1"}));
  l.push_back(Dense("fc_pose2", "relu4", 64, 64, rng));
  l.push_back(Simple("relu5", K::kReLU, {"fc_pose2"}));
  l.push_back(Simple("joined", K::kConcat, {"relu3", "relu5"}));
  l.push_back(Dense("fc_joint", "joined", 192, 128, rng));
  l.push_back(Simple("relu6", K::kReLU, {"fc_joint"}));
  l.push_back(Simple("drop", K::kDropout, {"relu6"}));
  l.push_back(Dense("fc_out", "drop", 128, 1, rng));
  l.push_back(Simple("prob", K::kSigmoid, {"fc_out"}));
  std::vector<nn::InputSpec> inputs(2);
  inputs[0].name = "voxels";
  inputs[0].shape = {2, 32, 32, 32};
  inputs[1].name = "pose";
  inputs[1].shape = {12};
  return nn::Network::Build(std::move(inputs), std::move(l), "prob",
                            R"j({"data": "random weights, for tests"})j");
}

}  // namespace vhgrasp::testing
