#pragma once
/// \file
/// The contract between a trained grasp network and S6 (design §1 S6, §7): what `nn::Network` must look like
/// to score grasps. The engine runs any graph; a grasp scorer needs exactly this one shape.

#include <string>

#include "vhgrasp/nn/network.hpp"

namespace vhgrasp::scoring {

/// Checks that net takes the grasp-aligned view (two inputs, in this order: the voxels 2×32×32×32 and the
/// pose 12, as features::VoxelView makes them) and gives one probability per grasp: its output is a sigmoid
/// layer of shape [1], so P_G ∈ [0, 1] (a logit, or two outputs, would be read as a P_G silently). Throws
/// ModelError naming source and the offending input or layer.
void CheckGraspNetwork(const nn::Network& net, const std::string& source);

}  // namespace vhgrasp::scoring
