#pragma once
/// \file
/// The paper's baseline S6 score: the planner's own wrench-space quality on the estimated mesh.

#include <vector>

#include "vhgrasp/core/grasp.hpp"

namespace vhgrasp::planning {

/// Sets every grasp's score to its planner quality ε (Ferrari–Canny L1 on the estimated mesh), the baseline
/// the paper compares its network against ("the planner's own score on the GPIS mesh"). Stateless.
class BaselineScorer {
 public:
  void Score(std::vector<Grasp>& grasps) const;
};

/// Sorts grasps by score, best first; ties keep their order (stable), so the ranking is deterministic.
void RankByScore(std::vector<Grasp>& grasps);

}  // namespace vhgrasp::planning
