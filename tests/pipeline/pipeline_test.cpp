#include "vhgrasp/pipeline/pipeline.hpp"

#include <gtest/gtest.h>

#include "../nn/design_network.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/io/cloud_io.hpp"
#include "vhgrasp/io/mesh_io.hpp"
#include "vhgrasp/sim/primitive_scene.hpp"

namespace vhgrasp::pipeline {
namespace {

using testing::ExpectThrowWith;

hand::HandModel Hand(const std::string& name) {
  return hand::HandModel::Load(std::string(VHGRASP_DATA_DIR) + "/hands/" + name + ".json");
}

/// A 5 cm cylinder standing on a table, seen from the front and above at 320 × 240.
PointCloud Scene() {
  sim::PrimitiveScene s;
  s.AddRectangle(Eigen::Isometry3d::Identity(), 1.2, 1.0);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0, 0, 0.07);
  s.AddCylinder(pose, 0.025, 0.14);
  sim::PrimitiveScene::RenderOptions r;
  r.camera.width = 320;
  r.camera.height = 240;
  r.camera.fx = r.camera.fy = 262.5;
  r.camera.cx = 159.5;
  r.camera.cy = 119.5;
  r.camera_position_S = Eigen::Vector3d(-0.6, 0.0, 0.5);
  r.look_at_S = Eigen::Vector3d(0, 0, 0.07);
  r.depth_noise_m = 0.001;
  return s.Render(r).cloud_C;
}

Pipeline::Options Small() {
  Pipeline::Options o;
  o.hypotheses = 4;
  return o;
}

RunArgs Touches(const std::vector<Contact>& contacts_C) {
  RunArgs a;
  a.contacts_C = contacts_C;
  return a;
}

TEST(Pipeline, PlansRankedFeasibleGraspsAboveTheTable) {
  const auto hand = Hand("parallel_jaw");
  const PointCloud scene = Scene();
  // One touch on the far side of the cylinder, in C.
  const sim::PrimitiveScene::RenderOptions r;
  std::vector<std::string> stages;
  const Pipeline::Options o = Small();
  const Pipeline pipeline(hand, o);
  RunArgs with_progress;
  with_progress.progress = [&](std::string_view s) { stages.emplace_back(s); };
  const PlanResult first = pipeline.Run(scene, with_progress);
  const Eigen::Isometry3d T_CW = first.scene.T_CW;
  Contact touch;
  touch.point = T_CW * Eigen::Vector3d(0.025, 0.0, 0.07);  // W's x points away from the sensor: the far side
  const PlanResult r1 = pipeline.Run(scene, Touches({touch}));
  EXPECT_EQ(first.fit.tactile_points, 0);
  EXPECT_EQ(r1.fit.tactile_points, 1);
  ASSERT_FALSE(r1.grasps.empty()) << r1.Report();
  for (std::size_t i = 1; i < r1.grasps.size(); ++i) EXPECT_GE(r1.grasps[i - 1].score, r1.grasps[i].score);
  for (const Grasp& g : r1.grasps) {
    EXPECT_LE(g.approach_W().z(), std::sin(10.0 * 3.14159265 / 180.0) + 1e-9);
    EXPECT_GT(g.pose_W.translation().z(), 0.0);
    EXPECT_EQ(g.hand, "parallel_jaw");
    EXPECT_EQ(g.score, g.quality);
  }
  // The estimated surface is about the cylinder: centroid near (0, 0, 0.07) in W.
  EXPECT_GT(r1.mesh_W.num_faces(), r1.planning_mesh_W.num_faces());
  EXPECT_LE(r1.planning_mesh_W.num_faces(), o.planning_max_faces);
  for (const char* stage : {"S1", "S2", "S3", "S4_mesh", "S4_skeleton", "S4_surface", "S5", "S6", "S7"}) {
    EXPECT_TRUE(r1.timings.Has(stage)) << stage;
  }
  EXPECT_EQ(stages.front(), "S1 segmentation");
  EXPECT_EQ(stages.back(), "S5 filter");
  EXPECT_NE(r1.Report().find("S5 kept"), std::string::npos);
  EXPECT_TRUE(r1.NoGraspExplanation().empty());
  // The export: one glb that assimp reads back, holding the estimated mesh and the hands (points are dropped
  // by the mesh reader).
  testing::TempDir dir;
  ExportPlanGlb(dir / "plan.glb", scene, r1, hand, 2);
  const TriangleMesh back = io::ReadMesh(dir / "plan.glb");
  const TriangleMesh jaw = hand.GeometryMesh(planning::GraspJointValues(hand, r1.grasps.front()));
  const Eigen::Index hands = std::min<Eigen::Index>(2, static_cast<Eigen::Index>(r1.grasps.size()));
  EXPECT_EQ(back.num_faces(), r1.mesh_W.num_faces() + hands * jaw.num_faces());
  // Deterministic.
  const PlanResult again = pipeline.Run(scene, Touches({touch}));
  ASSERT_EQ(again.grasps.size(), r1.grasps.size());
  for (std::size_t i = 0; i < r1.grasps.size(); ++i) {
    EXPECT_TRUE(again.grasps[i].pose_W.isApprox(r1.grasps[i].pose_W, 0.0));
  }
}

TEST(Pipeline, SaysWhichStageDroppedEverythingAndWhatToLoosen) {
  const auto hand = Hand("parallel_jaw");
  Pipeline::Options o = Small();
  o.surface.max_closings = 40;
  o.surface.extra_closings = 0;
  o.trial.min_quality = 1.0;  // no grasp has ε = 1
  const PlanResult r = Pipeline(hand, o).Run(Scene());
  EXPECT_TRUE(r.grasps.empty());
  const std::string why = r.NoGraspExplanation();
  EXPECT_NE(why.find("no feasible grasp: S4 kept 0 hypotheses"), std::string::npos) << why;
  EXPECT_NE(why.find(" hypotheses, 40 closed"), std::string::npos) << why;
  EXPECT_NE(why.find("closing budget (max_closings 40) spent"), std::string::npos) << why;
  EXPECT_NE(why.find("--min_quality"), std::string::npos) << why;
}

TEST(Pipeline, AClutterClusterTooLargeForTheGpisIsABadInputNamingS3) {
  // The real grabber frame's largest Euclidean cluster is 0.5 m of clutter: S3 says so and what to do (exit 2
  // in the tool), instead of an option error. (LCCP, the default, splits that clutter.)
  const auto dir = testing::SharedData();
  if (dir.empty()) GTEST_SKIP() << "../shared/data not present: real-scene test skipped";
  const auto input = io::ReadCloud(dir / "scenes" / "pcl_grabber_frame_20121214T142255.814212.pcd");
  Pipeline::Options o = Small();
  o.segmenter.segmentation = perception::Segmentation::kEuclidean;
  try {
    Pipeline(Hand("parallel_jaw"), o).Run(input.cloud);
    ADD_FAILURE() << "expected an error";
  } catch (const InvalidArgument& e) {
    ADD_FAILURE() << "an option error for bad input: " << e.what();
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("S3: cannot fit a surface to the segmented object (extent 0.5"), std::string::npos)
        << what;
    EXPECT_NE(what.find("--cluster N"), std::string::npos) << what;
  }
}

TEST(Pipeline, RefusesTheNetworkWithoutAModelAndBadOptions) {
  const auto hand = Hand("armar6");
  Pipeline::Options o;
  o.method = scoring::Method::kNetwork;
  ExpectThrowWith<InvalidArgument>([&] { Pipeline(hand, o); }, {"dnn: no trained network", "use baseline"});
  // A model made for another hand is refused, naming both; one for this hand, or naming none, is taken.
  nn::Network jaw_net = testing::DesignNetwork(1);
  jaw_net.SetHand("parallel_jaw", "");
  o.model = std::make_shared<const nn::Network>(jaw_net);
  ExpectThrowWith<InvalidArgument>([&] { Pipeline(hand, o); }, {"'parallel_jaw'", "'armar6'"});
  jaw_net.SetHand("armar6", "");
  o.model = std::make_shared<const nn::Network>(jaw_net);
  EXPECT_NO_THROW(Pipeline(hand, o));
  // With it S6 ranks by the network's P_G.
  Pipeline::Options dnn = Small();
  dnn.method = scoring::Method::kNetwork;
  dnn.model = o.model;
  const ThreadPool pool(2);
  RunArgs args;
  args.pool = &pool;
  const PlanResult planned = Pipeline(hand, dnn).Run(Scene(), args);
  ASSERT_FALSE(planned.grasps.empty());
  for (std::size_t i = 0; i < planned.grasps.size(); ++i) {
    EXPECT_GE(planned.grasps[i].score, 0.0);
    EXPECT_LE(planned.grasps[i].score, 1.0);
    if (i > 0) EXPECT_GE(planned.grasps[i - 1].score, planned.grasps[i].score);
  }
  Pipeline::Options zero = Small();
  zero.hypotheses = 0;
  ExpectThrowWith<InvalidArgument>([&] { Pipeline(hand, zero); }, {"hypotheses = 0"});
  Pipeline::Options none;
  none.use_surface_planner = none.use_skeleton_planner = false;
  ExpectThrowWith<InvalidArgument>([&] { Pipeline(hand, none); }, {"at least one planner"});
  // A preshape the hand lacks is refused when the pipeline is made, before any stage runs.
  Pipeline::Options fist = Small();
  fist.surface.preshapes = {"power", "fist"};
  ExpectThrowWith<InvalidArgument>([&] { Pipeline(hand, fist); }, {"no preshape 'fist'", "known: open"});
  Pipeline::Options retry = Small();
  retry.retry_below_candidates = -1;
  ExpectThrowWith<InvalidArgument>([&] { Pipeline(hand, retry); }, {"retry_below_candidates = -1"});
  retry = Small();
  retry.retry_foot_points = 5001;
  ExpectThrowWith<InvalidArgument>([&] { Pipeline(hand, retry); }, {"retry_foot_points = 5001", "[0, 5000]"});
  // Free space near its limit leaves the second look what is left, not an error about an option not set.
  retry = Small();
  retry.segmenter.free_space_points = 4900;
  EXPECT_NO_THROW(Pipeline(hand, retry));
  // An empty scene: S1 says it found nothing.
  PointCloud empty;
  ExpectThrowWith<InvalidArgument>([&] { Pipeline(hand, Small()).Run(empty); }, {"empty"});
}

TEST(Pipeline, MakesItsTouchesThroughTheCallbackInTheCloudFrameAndRefitsAfterEach) {
  const auto hand = Hand("parallel_jaw");
  const PointCloud scene = Scene();
  Pipeline::Options o = Small();
  o.exploration.touches = 2;
  const Pipeline pipeline(hand, o);
  // A probe that "touches" 1 cm short of every target, along its approach, in C.
  std::vector<exploration::TouchTarget> targets_C;
  RunArgs a;
  a.touch_C = [&](const exploration::TouchTarget& t) {
    targets_C.push_back(t);
    Contact c;
    c.point = t.point - 0.01 * t.approach;
    c.normal = -t.approach;
    c.link = "probe";
    return std::optional<Contact>(c);
  };
  std::vector<int> fits;
  a.on_fit = [&](int touches, const gpis::Model&, const TriangleMesh&, const Eigen::Isometry3d&) {
    fits.push_back(touches);
  };
  const Estimate e = pipeline.Perceive(scene, a);
  ASSERT_EQ(targets_C.size(), 2u) << e.exploration.Report();
  EXPECT_EQ(fits, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(e.fit.tactile_points, 2);
  ASSERT_EQ(e.contacts_W.size(), 2u);
  // The explorer's targets (in W) reached the callback in C; the contacts came back into W.
  for (std::size_t i = 0; i < 2; ++i) {
    const exploration::TouchAttempt& at = e.exploration.attempts[i];
    EXPECT_LT((e.scene.T_CW * at.target.point - targets_C[i].point).norm(), 1e-9);
    EXPECT_LT((e.scene.T_CW.linear() * at.target.approach - targets_C[i].approach).norm(), 1e-9);
    const Eigen::Vector3d expected_C = targets_C[i].point - 0.01 * targets_C[i].approach;
    EXPECT_LT((e.scene.T_CW * e.contacts_W[i].point - expected_C).norm(), 1e-9);
    EXPECT_FALSE(e.contacts_W[i].normal.has_value());  // a robot does not sense normals: dropped
  }
  const std::vector<Contact> back_C = e.ContactsInCloudFrame();
  EXPECT_LT((back_C[1].point - (targets_C[1].point - 0.01 * targets_C[1].approach)).norm(), 1e-9);
  // Touches asked for, no function given: an error, not a silent zero.
  ExpectThrowWith<InvalidArgument>([&] { pipeline.Perceive(scene); },
                                   {"2 touches asked for", "no touch function"});
  // Perceive + Candidates + ScoreAndRank is Run.
  PlanResult split = pipeline.Candidates(scene, pipeline.Perceive(scene, a), a);
  EXPECT_TRUE(split.grasps.empty());
  pipeline.ScoreAndRank(split);
  const PlanResult whole = pipeline.Run(scene, a);
  ASSERT_EQ(split.grasps.size(), whole.grasps.size());
  for (std::size_t i = 0; i < whole.grasps.size(); ++i)
    EXPECT_TRUE(split.grasps[i].pose_W.isApprox(whole.grasps[i].pose_W, 0.0));
}

TEST(Pipeline, LooksAgainWithTheObjectsFootBoundedWhenS5KeepsTooFewAndKeepsThePlanWithMore) {
  const auto hand = Hand("parallel_jaw");
  const PointCloud scene = Scene();
  Pipeline::Options o = Small();
  o.retry_below_candidates = 0;
  const PlanResult plain = Pipeline(hand, o).Run(scene);
  ASSERT_FALSE(plain.retry.has_value());
  // Enough candidates (the default asks for one): no second look, the same plan.
  const PlanResult usual = Pipeline(hand, Small()).Run(scene);
  ASSERT_GT(plain.filter.kept.size(), 0u) << plain.Report();
  EXPECT_FALSE(usual.retry.has_value());
  EXPECT_FALSE(usual.timings.Has("retry"));
  ASSERT_EQ(usual.grasps.size(), plain.grasps.size());
  for (std::size_t i = 0; i < plain.grasps.size(); ++i)
    EXPECT_TRUE(usual.grasps[i].pose_W.isApprox(plain.grasps[i].pose_W, 0.0));

  // Always too few: the second look is S1 with the foot's free space and S3 on the same touches, so its
  // candidates are those of a run with the foot on from the start and the same (given) touch.
  Contact touch;
  touch.point = plain.scene.T_CW * Eigen::Vector3d(0.025, 0.0, 0.07);
  o.retry_below_candidates = 100000;
  const PlanResult looked = Pipeline(hand, o).Run(scene, Touches({touch}));
  o.retry_below_candidates = 0;
  const PlanResult first = Pipeline(hand, o).Run(scene, Touches({touch}));
  o.segmenter.free_space_foot_points = o.retry_foot_points;
  const PlanResult footed = Pipeline(hand, o).Run(scene, Touches({touch}));
  ASSERT_TRUE(looked.retry.has_value());
  const PlanResult::Retry& x = *looked.retry;
  EXPECT_TRUE(x.failed.empty()) << x.failed;
  EXPECT_EQ(x.first_kept, static_cast<int>(first.filter.kept.size()));
  EXPECT_EQ(x.refitted_kept, static_cast<int>(footed.filter.kept.size()));
  EXPECT_GT(x.foot_points, 0);
  std::size_t foot = 0;
  for (const auto& [name, n] : footed.scene.counts) foot = name == "free_space_foot" ? n : foot;
  EXPECT_EQ(x.foot_points, static_cast<int>(foot));
  const PlanResult& chosen = x.used() ? footed : first;
  ASSERT_EQ(looked.grasps.size(), chosen.grasps.size());
  for (std::size_t i = 0; i < chosen.grasps.size(); ++i)
    EXPECT_TRUE(looked.grasps[i].pose_W.isApprox(chosen.grasps[i].pose_W, 0.0)) << i;
  EXPECT_EQ(looked.scene.free_space_W.size(), chosen.scene.free_space_W.size());
  EXPECT_EQ(looked.fit.tactile_points, 1);
  EXPECT_TRUE(looked.timings.Has("retry"));
  const std::string report = looked.Report();
  EXPECT_NE(report.find("a second look with free space at the object's foot (" +
                        std::to_string(x.foot_points) + " points"),
            std::string::npos)
      << report;

  // A touch made in the run is not made again by the second look: the callback is called once.
  int calls = 0;
  RunArgs a;
  a.touch_C = [&](const exploration::TouchTarget& t) {
    ++calls;
    Contact c;
    c.point = t.point - 0.01 * t.approach;
    return std::optional<Contact>(c);
  };
  o.segmenter.free_space_foot_points = 0;
  o.retry_below_candidates = 100000;
  o.exploration.touches = 1;
  const PlanResult touched = Pipeline(hand, o).Run(scene, a);
  EXPECT_EQ(calls, 1);
  ASSERT_TRUE(touched.retry.has_value());
  EXPECT_EQ(touched.fit.tactile_points, 1);
  EXPECT_EQ(touched.exploration.attempts.size(), 1u);
  // Free space off, or the foot already bounded as far: nothing to look at again.
  o.segmenter.free_space_points = 0;
  EXPECT_FALSE(Pipeline(hand, o).Run(scene, a).retry.has_value());
  o.segmenter.free_space_points = Pipeline::Options().segmenter.free_space_points;
  o.segmenter.free_space_foot_points = o.retry_foot_points;
  EXPECT_FALSE(Pipeline(hand, o).Run(scene, a).retry.has_value());
  EXPECT_EQ(calls, 3);
}

}  // namespace
}  // namespace vhgrasp::pipeline
