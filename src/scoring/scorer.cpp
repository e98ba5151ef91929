#include "vhgrasp/scoring/scorer.hpp"

#include <algorithm>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp::scoring {

std::string_view ToString(Method method) { return method == Method::kBaseline ? "baseline" : "dnn"; }

Method ParseMethod(std::string_view text) {
  if (text == "baseline") return Method::kBaseline;
  if (text == "dnn") return Method::kNetwork;
  throw InvalidArgument("scoring method '" + std::string(text) + "': expected baseline or dnn");
}

std::vector<double> BaselineScorer::Score(const std::vector<Grasp>& grasps, const ScoringContext&) const {
  std::vector<double> scores;
  scores.reserve(grasps.size());
  for (const Grasp& g : grasps) scores.push_back(g.quality);
  return scores;
}

std::unique_ptr<Scorer> MakeScorer(Method method) {
  if (method == Method::kBaseline) return std::make_unique<BaselineScorer>();
  throw InvalidArgument(
      "scoring method dnn: no trained network given (load a .vgnn model, e.g. models/HAND.vgnn, or use "
      "baseline)");
}

void ApplyScoresAndRank(std::vector<Grasp>& grasps, const std::vector<double>& scores) {
  if (scores.size() != grasps.size()) {
    throw InvalidArgument("ApplyScoresAndRank: " + std::to_string(scores.size()) + " scores for " +
                          std::to_string(grasps.size()) + " grasps");
  }
  for (std::size_t i = 0; i < grasps.size(); ++i) grasps[i].score = scores[i];
  std::stable_sort(grasps.begin(), grasps.end(),
                   [](const Grasp& a, const Grasp& b) { return a.score > b.score; });
}

}  // namespace vhgrasp::scoring
