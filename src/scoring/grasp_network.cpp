#include "vhgrasp/scoring/grasp_network.hpp"

#include <algorithm>
#include <vector>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp::scoring {

void CheckGraspNetwork(const nn::Network& net, const std::string& source) {
  const auto& in = net.inputs();
  const std::vector<int> voxels = {2, 32, 32, 32};
  const std::vector<int> pose = {12};
  if (in.size() != 2 || in[0].shape != voxels || in[1].shape != pose) {
    std::string found = std::to_string(in.size()) + " input(s):";
    for (const auto& i : in) found += " " + i.name + " " + nn::Tensor::ShapeString(i.shape);
    throw ModelError(source, "(inputs)", "inputs voxels 2×32×32×32 and pose 12", found);
  }
  const auto& layers = net.layers();
  const auto out =
      std::find_if(layers.begin(), layers.end(), [&](const nn::Layer& l) { return l.name == net.output(); });
  if (out == layers.end() || out->kind != nn::LayerKind::kSigmoid) {
    throw ModelError(source, net.output(), "a sigmoid output layer (P_G in [0, 1])",
                     out == layers.end() ? "none" : "a " + std::string(nn::ToString(out->kind)) + " layer");
  }
  if (net.output_shape() != std::vector<int>{1}) {
    throw ModelError(source, net.output(), "one output value per grasp",
                     "shape " + nn::Tensor::ShapeString(net.output_shape()));
  }
}

}  // namespace vhgrasp::scoring
