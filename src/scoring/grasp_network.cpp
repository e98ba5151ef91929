#include "vhgrasp/scoring/grasp_network.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/features/voxel_view.hpp"
#include "vhgrasp/scoring/grasp_views.hpp"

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

NetworkScorer::NetworkScorer(std::shared_ptr<const nn::Network> net, const std::string& source,
                             const features::VoxelView::Options& view)
    : net_(std::move(net)), view_(view) {
  if (!net_) throw InvalidArgument("NetworkScorer: no network");
  CheckGraspNetwork(*net_, source);
}

std::vector<double> NetworkScorer::Score(const std::vector<Grasp>& grasps,
                                         const ScoringContext& context) const {
  std::vector<double> scores;
  if (grasps.empty()) return scores;
  scores.reserve(grasps.size());
  const GraspViews views(context, context.pool, view_);
  const std::size_t batch = std::min<std::size_t>(kBatch, grasps.size());
  nn::Tensor voxels({static_cast<int>(batch), features::VoxelView::kChannels, features::VoxelView::kCells,
                     features::VoxelView::kCells, features::VoxelView::kCells});
  nn::Tensor pose({static_cast<int>(batch), features::VoxelView::kPoseFeatures});
  nn::Workspace ws;
  nn::Tensor out;
  nn::Network::RunOptions ro;
  ro.pool = context.pool;
  for (std::size_t first = 0; first < grasps.size(); first += batch) {
    const std::size_t n = std::min(batch, grasps.size() - first);
    const std::vector<Grasp> part(grasps.begin() + static_cast<std::ptrdiff_t>(first),
                                  grasps.begin() + static_cast<std::ptrdiff_t>(first + n));
    if (n != batch) {
      voxels = nn::Tensor({static_cast<int>(n), features::VoxelView::kChannels, features::VoxelView::kCells,
                           features::VoxelView::kCells, features::VoxelView::kCells});
      pose = nn::Tensor({static_cast<int>(n), features::VoxelView::kPoseFeatures});
    }
    views.Compute(part, voxels.data(), pose.data(), context.pool);
    net_->Run({&voxels, &pose}, out, ws, ro);
    for (std::size_t i = 0; i < n; ++i) {
      const double p = out.data()[i];
      if (!std::isfinite(p))
        throw ModelError("(output)", "a finite P_G for grasp " + std::to_string(first + i),
                         FormatValue(p) + " (the model's weights overflow on this input)");
      scores.push_back(p);
    }
  }
  return scores;
}

std::unique_ptr<Scorer> MakeScorer(Method method, const std::shared_ptr<const nn::Network>& model) {
  if (method == Method::kNetwork && model) return std::make_unique<NetworkScorer>(model);
  return MakeScorer(method);
}

}  // namespace vhgrasp::scoring
