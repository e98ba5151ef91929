// scoring: the S6 interface, the baseline, and the ranking.
#include "vhgrasp/scoring/scorer.hpp"

#include <gtest/gtest.h>

#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"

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

}  // namespace
}  // namespace vhgrasp::scoring
