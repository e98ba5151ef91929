#pragma once
/// \file
/// The contract between a trained grasp network and S6 (design §1 S6, §7): what `nn::Network` must look like
/// to score grasps. The engine runs any graph; a grasp scorer needs exactly this one shape.

#include <memory>
#include <string>

#include "vhgrasp/nn/network.hpp"
#include "vhgrasp/scoring/grasp_views.hpp"
#include "vhgrasp/scoring/scorer.hpp"

namespace vhgrasp::scoring {

/// Checks that net takes the grasp-aligned view (two inputs, in this order: the voxels 2×32×32×32 and the
/// pose 12, as features::VoxelView makes them) and gives one probability per grasp: its output is a sigmoid
/// layer of shape [1], so P_G ∈ [0, 1] (a logit, or two outputs, would be read as a P_G silently). Throws
/// ModelError naming source and the offending input or layer.
void CheckGraspNetwork(const nn::Network& net, const std::string& source);

/// S6 with the network: each grasp's view of the estimate (scoring::GraspViews, the code the training data
/// was made with) through the model, in batches of at most kBatch grasps (memory stays bounded for any
/// number of grasps), on the context's pool. Score is P_G ∈ [0, 1]; a non-finite output is a ModelError.
class NetworkScorer final : public Scorer {
 public:
  static constexpr int kBatch = 64;
  /// Throws ModelError when net is not a grasp network (CheckGraspNetwork), InvalidArgument when null.
  explicit NetworkScorer(std::shared_ptr<const nn::Network> net, const std::string& source = "network",
                         const features::VoxelView::Options& view = GraspViews::ViewOptions());
  Method method() const override { return Method::kNetwork; }
  std::vector<double> Score(const std::vector<Grasp>& grasps, const ScoringContext& context) const override;
  const nn::Network& network() const { return *net_; }

 private:
  std::shared_ptr<const nn::Network> net_;
  features::VoxelView::Options view_;
};

/// MakeScorer with a model for kNetwork (ignored by kBaseline). Throws InvalidArgument for kNetwork without
/// one.
std::unique_ptr<Scorer> MakeScorer(Method method, const std::shared_ptr<const nn::Network>& model);

}  // namespace vhgrasp::scoring
