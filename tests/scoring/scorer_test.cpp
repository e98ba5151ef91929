// scoring: the S6 interface, the baseline, and the ranking.
#include "vhgrasp/scoring/scorer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "../nn/design_network.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/meshing/marching_cubes.hpp"
#include "vhgrasp/scoring/grasp_network.hpp"
#include "vhgrasp/scoring/grasp_views.hpp"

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

TEST(Scoring, MethodsSpellOneWayAndTheNetworkNeedsAModel) {
  EXPECT_EQ(ParseMethod("baseline"), Method::kBaseline);
  EXPECT_EQ(ParseMethod("dnn"), Method::kNetwork);
  EXPECT_EQ(ToString(Method::kNetwork), "dnn");
  EXPECT_EQ(ParseMethod(ToString(Method::kBaseline)), Method::kBaseline);
  ExpectThrowWith<InvalidArgument>([] { ParseMethod("cnn"); }, {"'cnn': expected baseline or dnn"});
  ExpectThrowWith<InvalidArgument>([] { MakeScorer(Method::kNetwork); },
                                   {"no trained network", "use baseline"});
  ExpectThrowWith<InvalidArgument>([] { MakeScorer(Method::kNetwork, nullptr); }, {"no trained network"});
  EXPECT_EQ(MakeScorer(Method::kBaseline, nullptr)->method(), Method::kBaseline);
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

/// A sphere's GPIS and a ring of grasps around it, as S6 sees them.
struct SphereScene {
  SphereScene() {
    const int n = 60;
    cloud.points.resize(3, n);
    cloud.normals.resize(3, n);
    for (int i = 0; i < n; ++i) {
      const double z = -1.0 + 2.0 * (i + 0.5) / n, phi = 2.399963 * i, r = std::sqrt(1 - z * z);
      const Eigen::Vector3f nn(static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)),
                               static_cast<float>(z));
      cloud.points.col(i) = 0.04f * nn + Eigen::Vector3f(0, 0, 0.04f);
      cloud.normals.col(i) = nn;
    }
    model.emplace(gpis::Gpis().Fit(cloud));
    mesh = meshing::MarchingCubes().Run(*model).mesh;
    for (int i = 0; i < 70; ++i) {
      Grasp g;
      const double a = 0.09 * i;
      g.pose_W.linear() = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                          Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
      g.pose_W.translation() = Eigen::Vector3d(-0.07 * std::cos(a), -0.07 * std::sin(a), 0.04 + 0.001 * i);
      grasps.push_back(g);
    }
  }
  PointCloud cloud;
  std::optional<gpis::Model> model;
  TriangleMesh mesh;
  std::vector<Contact> touches;
  std::vector<Grasp> grasps;
};

TEST(Scoring, TheNetworkScorerRunsTheViewsThroughTheModelInBatchesOnAnyPool) {
  const SphereScene s;
  auto net = std::make_shared<const nn::Network>(testing::DesignNetwork(3));
  const NetworkScorer scorer(net);
  EXPECT_EQ(scorer.method(), Method::kNetwork);
  const ScoringContext context{*s.model, s.mesh, s.cloud, s.touches};
  const std::vector<double> all = scorer.Score(s.grasps, context);  // two batches: 64 + 6
  ASSERT_EQ(all.size(), s.grasps.size());
  // The oracle: the views by GraspViews and the network on one grasp at a time.
  const GraspViews views(context);
  std::vector<float> voxels(features::VoxelView::kFloatsPerView), pose(12);
  for (std::size_t i : {std::size_t{0}, std::size_t{63}, std::size_t{64}, std::size_t{69}}) {
    nn::Tensor v({1, 2, 32, 32, 32}), p({1, 12}), out;
    views.Compute({s.grasps[i]}, v.data(), p.data());
    nn::Workspace ws;
    net->Run({&v, &p}, out, ws);
    EXPECT_NEAR(all[i], out.data()[0], 1e-6) << i;
  }
  for (double v : all) {
    EXPECT_GE(v, 0.0);
    EXPECT_LE(v, 1.0);
  }
  EXPECT_GT(*std::max_element(all.begin(), all.end()) - *std::min_element(all.begin(), all.end()), 1e-6)
      << "every grasp scored the same: the views do not reach the network";
  const ThreadPool pool(2);
  const ScoringContext pooled{*s.model, s.mesh, s.cloud, s.touches, &pool};
  EXPECT_EQ(scorer.Score(s.grasps, pooled), all);
  EXPECT_TRUE(scorer.Score({}, context).empty());
}

TEST(Scoring, TheNetworkScorerRefusesNonFiniteOutputsAndOtherGraphs) {
  const SphereScene s;
  std::vector<nn::Layer> layers = testing::DesignNetwork(4).layers();
  for (auto& l : layers) {
    // Finite weights whose products overflow: fc_joint's outputs all >= 3e38, fc_out's terms +inf and -inf,
    // their sum NaN.
    if (l.name == "fc_joint") {
      for (std::size_t i = 0; i < l.weight.size(); ++i) l.weight[i] = 3e38f;
      for (std::size_t i = 0; i < l.bias.size(); ++i) l.bias[i] = 3e38f;
    }
    if (l.name == "fc_out") {
      for (std::size_t i = 0; i < l.weight.size(); ++i) l.weight[i] = i % 2 ? 3e38f : -3e38f;
    }
  }
  const nn::Network good = testing::DesignNetwork(4);
  auto overflow = std::make_shared<const nn::Network>(nn::Network::Build(good.inputs(), layers, "prob"));
  const ScoringContext context{*s.model, s.mesh, s.cloud, s.touches};
  ExpectThrowWith<ModelError>([&] { NetworkScorer(overflow).Score(s.grasps, context); }, {"a finite P_G"});
  auto logit =
      std::make_shared<const nn::Network>(nn::Network::Build(good.inputs(), good.layers(), "fc_out"));
  ExpectThrowWith<ModelError>([&] { NetworkScorer n(logit, "logit.vgnn"); }, {"logit.vgnn"});
}

TEST(Scoring, AModelKeepsTheHandItWasTrainedFor) {
  nn::Network net = testing::DesignNetwork(5);
  EXPECT_TRUE(net.hand().empty());
  net.SetHand("armar6", std::string(64, 'a'));
  const nn::Network back = nn::Network::FromBytes(net.ToBytes(), "mem");
  EXPECT_EQ(back.hand(), "armar6");
  EXPECT_EQ(back.hand_sha256(), std::string(64, 'a'));
  std::string bytes = net.ToBytes();
  const std::string key = std::string("\"hand_sha256\":\"") + std::string(64, 'a');
  const std::size_t at = bytes.find(key);
  ASSERT_NE(at, std::string::npos);
  bytes[at + 16] = 'Z';  // not hex
  ExpectThrowWith<ModelError>([&] { nn::Network::FromBytes(bytes, "bad.vgnn"); }, {"hand_sha256"});
}

}  // namespace
}  // namespace vhgrasp::scoring
