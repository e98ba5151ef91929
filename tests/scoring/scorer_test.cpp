// scoring: the S6 interface, the baseline, and the ranking.
#include "vhgrasp/scoring/scorer.hpp"

#include <gtest/gtest.h>

#include "../nn/design_network.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/scoring/grasp_network.hpp"

namespace vhgrasp::scoring {
namespace {

using testing::ExpectThrowWith;

TEST(Scoring, BaselineScoresArePlannerEpsilonAndRankingIsStableBestFirst) {
  // A GPIS of a few points on a 5 cm sphere: the context a scorer sees (the baseline ignores it).
  PointCloud cloud;
  cloud.points.resize(3, 6);
  cloud.normals.resize(3, 6);
  const double r = 0.05;
  for (int i = 0; i < 6; ++i) {
    Eigen::Vector3f n = Eigen::Vector3f::Zero();
    n(i / 2) = (i % 2 == 0) ? 1.0F : -1.0F;
    cloud.points.col(i) = static_cast<float>(r) * n;
    cloud.normals.col(i) = n;
  }
  const gpis::Model model = gpis::Gpis().Fit(cloud);
  const TriangleMesh mesh;
  const std::vector<Contact> touches;
  const ScoringContext context{model, mesh, cloud, touches};
  std::vector<Grasp> grasps(4);
  const double eps[] = {0.02, 0.10, 0.02, 0.05};
  for (int i = 0; i < 4; ++i) {
    grasps[static_cast<std::size_t>(i)].quality = eps[i];
    grasps[static_cast<std::size_t>(i)].planner = "g" + std::to_string(i);
  }
  const std::unique_ptr<Scorer> scorer = MakeScorer(Method::kBaseline);
  EXPECT_EQ(scorer->method(), Method::kBaseline);
  const std::vector<double> scores = scorer->Score(grasps, context);
  EXPECT_EQ(scores, (std::vector<double>{0.02, 0.10, 0.02, 0.05}));
  ApplyScoresAndRank(grasps, scores);
  std::vector<std::string> order;
  for (const Grasp& g : grasps) order.push_back(g.planner);
  EXPECT_EQ(order, (std::vector<std::string>{"g1", "g3", "g0", "g2"}));  // ties keep their order
  EXPECT_EQ(grasps.front().score, 0.10);
  ExpectThrowWith<InvalidArgument>([&] { ApplyScoresAndRank(grasps, {1.0}); }, {"1 scores for 4 grasps"});
}

TEST(Scoring, MethodsSpellOneWayAndTheNetworkIsRefusedUntilAModelShips) {
  EXPECT_EQ(ParseMethod("baseline"), Method::kBaseline);
  EXPECT_EQ(ParseMethod("dnn"), Method::kNetwork);
  EXPECT_EQ(ToString(Method::kNetwork), "dnn");
  EXPECT_EQ(ParseMethod(ToString(Method::kBaseline)), Method::kBaseline);
  ExpectThrowWith<InvalidArgument>([] { ParseMethod("cnn"); }, {"'cnn': expected baseline or dnn"});
  ExpectThrowWith<InvalidArgument>([] { MakeScorer(Method::kNetwork); },
                                   {"no trained network", "use baseline"});
}

TEST(Scoring, AGraspNetworkTakesTheViewAndGivesOneProbability) {
  const nn::Network good = testing::DesignNetwork(1);
  EXPECT_NO_THROW(CheckGraspNetwork(good, "good.vgnn"));
  // The same graph read at its logit: a "P_G" of 3.0 was printed before.
  const nn::Network logit = nn::Network::Build(good.inputs(), good.layers(), "fc_out");
  ExpectThrowWith<ModelError>(
      [&] { CheckGraspNetwork(logit, "logit.vgnn"); },
      {"logit.vgnn: layer 'fc_out'", "a sigmoid output layer", "found a dense layer"});
  // Two outputs per grasp.
  std::vector<nn::Layer> layers = good.layers();
  Rng rng(2);
  for (auto& l : layers)
    if (l.name == "fc_out") l = testing::Dense("fc_out", "drop", 128, 2, rng);
  const nn::Network two = nn::Network::Build(good.inputs(), layers, "prob");
  ExpectThrowWith<ModelError>([&] { CheckGraspNetwork(two, "two.vgnn"); },
                              {"two.vgnn: layer 'prob'", "one output value per grasp", "shape 2"});
  // The wrong view.
  std::vector<nn::InputSpec> in = good.inputs();
  std::swap(in[0], in[1]);
  const nn::Network swapped = nn::Network::Build(in, good.layers(), "prob");
  ExpectThrowWith<ModelError>([&] { CheckGraspNetwork(swapped, "swapped.vgnn"); },
                              {"layer '(inputs)'", "pose 12", "found 2 input(s): pose 12 voxels 2×32×32×32"});
}

}  // namespace
}  // namespace vhgrasp::scoring
