#include "vhgrasp/planning/baseline_scorer.hpp"

#include <algorithm>

namespace vhgrasp::planning {

void BaselineScorer::Score(std::vector<Grasp>& grasps) const {
  for (Grasp& g : grasps) g.score = g.quality;
}

void RankByScore(std::vector<Grasp>& grasps) {
  std::stable_sort(grasps.begin(), grasps.end(),
                   [](const Grasp& a, const Grasp& b) { return a.score > b.score; });
}

}  // namespace vhgrasp::planning
