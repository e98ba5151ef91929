#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "test_meshes.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/hand/closer.hpp"
#include "vhgrasp/hand/collision.hpp"
#include "vhgrasp/meshing/decimate.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
#include "vhgrasp/planning/geometric_filter.hpp"
#include "vhgrasp/planning/skeleton_planner.hpp"
#include "vhgrasp/planning/surface_planner.hpp"
#include "vhgrasp/quality/force_closure.hpp"
#include "vhgrasp/quality/grasp_quality.hpp"
#include "vhgrasp/quality/wrench_space.hpp"
#include "vhgrasp/scoring/scorer.hpp"

namespace vhgrasp::planning {
namespace {

using testing::ExpectThrowWith;
using testing::MeshOf;

hand::HandModel Hand(const std::string& name) {
  return hand::HandModel::Load(std::string(VHGRASP_DATA_DIR) + "/hands/" + name + ".json");
}

using testing::SeedAt;

using testing::Box;
using testing::Can;
using testing::Mug;

/// Every grasp re-closed by a fresh closer on the same mesh: free at its open preshape and in force closure
/// by the linear program (the planners used the hull), and all pairwise distinct.
void ExpectReclosedInForceClosure(const hand::HandModel& hand, const TriangleMesh& mesh,
                                  const std::vector<Grasp>& grasps, const std::string& what) {
  const meshing::CollisionMesh object(mesh);
  const hand::HandCollision collision(hand, object);
  const Eigen::Vector3d o = meshing::VolumeCentroid(mesh);
  const double lambda = quality::TorqueScale(mesh, o);
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    const Grasp& g = grasps[i];
    hand::Closer::Options co;
    co.preshape = g.preshape;
    const hand::ClosingResult c = hand::Closer(hand, co).Close(object, g.pose_W);
    const Eigen::Isometry3d base = g.pose_W * hand.tcp().inverse();
    EXPECT_FALSE(collision.InCollision(base, hand.JointValues(hand.Preshape(g.preshape))))
        << what << " grasp " << i;
    ASSERT_FALSE(c.starts_in_collision) << what << " grasp " << i;
    EXPECT_TRUE(quality::LinearProgramTest(quality::ContactWrenches(c.contacts, o, lambda, hand.friction())))
        << what << " grasp " << i << ": " << c.contacts.size() << " contacts";
    EXPECT_GT(g.quality, 0.0) << what << " grasp " << i;
    std::vector<Grasp> others = grasps;
    others.erase(others.begin() + static_cast<std::ptrdiff_t>(i));
    EXPECT_TRUE(IsDistinct(g, others, 0.005, 0.1745, HandRollPeriod(hand)))
        << what << " grasp " << i << " has a duplicate";
  }
}

const std::vector<std::pair<std::string, TriangleMesh>>& Shapes() {
  static const std::vector<std::pair<std::string, TriangleMesh>> shapes = {
      {"box", Box()}, {"cylinder", Can()}, {"mug", Mug()}};
  return shapes;
}

TEST(SurfacePlanner, FindsDistinctForceClosureGraspsOnABoxACylinderAndAMug) {
  for (const std::string hand_name : {"armar6", "parallel_jaw"}) {
    const auto hand = Hand(hand_name);
    SurfacePlanner::Options o;
    o.hypotheses = 4;
    o.max_attempts = 400;
    const SurfacePlanner planner(hand, o);
    for (const auto& [shape, mesh] : Shapes()) {
      const std::string name = hand_name + " on the " + shape;
      const PlannerResult r = planner.Plan(mesh);
      EXPECT_EQ(r.grasps.size(), 4U) << name << ": " << r.Report();
      for (const Grasp& g : r.grasps) EXPECT_TRUE(g.planner == "surface" || g.planner == "top") << g.planner;
      ExpectReclosedInForceClosure(hand, mesh, r.grasps, name);
    }
  }
}

// The parallel jaw turned half a turn about its approach is the same hand: the same pads close on the same
// points. Its planners sample rolls over half a turn and count a grasp and its half-turn as one; the
// five-finger hand, and a jaw with one pad thicker, are not symmetric.
TEST(SurfacePlanner, AHalfTurnOfTheSymmetricJawIsTheSameGraspAndIsNotKeptTwice) {
  const auto jaw = Hand("parallel_jaw");
  EXPECT_EQ(HandRollPeriod(jaw), 2);
  EXPECT_EQ(HandRollPeriod(Hand("armar6")), 1);
  std::string text = testing::ReadText(std::string(VHGRASP_DATA_DIR) + "/hands/parallel_jaw.json");
  const std::string pad = "\"size\": [\n      0.02,\n      0.01,";
  ASSERT_NE(text.find(pad), std::string::npos);
  text.replace(text.find(pad), pad.size(), "\"size\": [\n      0.02,\n      0.012,");
  EXPECT_EQ(HandRollPeriod(hand::HandModel::Parse(text, "lopsided_jaw.json")), 1);

  // The ground truth agrees: a grasp on the box and its half-turn close on the same contacts.
  const TriangleMesh box = Box();
  const meshing::CollisionMesh object(box);
  SurfacePlanner::Options o;
  o.hypotheses = 12;
  o.max_attempts = 800;
  const PlannerResult r = SurfacePlanner(jaw, o).Plan(box);
  ASSERT_GE(r.grasps.size(), 6U) << r.Report();
  EXPECT_NE(r.Report().find("4 rolls over half a turn"), std::string::npos) << r.Report();
  EXPECT_EQ(SurfacePlanner(Hand("armar6"), o).Plan(box).Report().find("half a turn"), std::string::npos);
  const Eigen::Matrix3d half_turn = Eigen::Vector3d(-1.0, -1.0, 1.0).asDiagonal();
  for (const Grasp& g : r.grasps) {
    Eigen::Isometry3d turned = g.pose_W;
    turned.linear() = g.pose_W.linear() * half_turn;
    hand::Closer::Options co;
    co.preshape = g.preshape;
    const hand::ClosingResult a = hand::Closer(jaw, co).Close(object, g.pose_W);
    const hand::ClosingResult b = hand::Closer(jaw, co).Close(object, turned);
    ASSERT_EQ(a.contacts.size(), b.contacts.size());
    for (const Contact& ca : a.contacts) {
      double nearest = std::numeric_limits<double>::infinity();
      for (const Contact& cb : b.contacts) nearest = std::min(nearest, (ca.point - cb.point).norm());
      EXPECT_LT(nearest, 1e-3) << ca.point.transpose();
    }
    // And the duplicate rule: the same grasp for the jaw, another one for a hand that is not symmetric.
    Grasp twin = g;
    twin.pose_W = turned;
    EXPECT_FALSE(IsDistinct(twin, {g}, 0.005, 0.1745, 2));
    EXPECT_TRUE(IsDistinct(twin, {g}, 0.005, 0.1745, 1));
  }
  // Among the kept grasps no two are a half-turn apart (rolls over half a turn; before, the jaw's four
  // rolls at 90° made two such pairs per surface point).
  for (std::size_t i = 0; i < r.grasps.size(); ++i)
    for (std::size_t j = i + 1; j < r.grasps.size(); ++j)
      EXPECT_TRUE(IsDistinct(r.grasps[j], {r.grasps[i]}, 0.005, 0.1745, 2)) << i << " " << j;
}

TEST(SkeletonPlanner, FindsDistinctForceClosureGraspsOnABoxACylinderAndAMug) {
  // The five-finger hand (aperture 12 cm: precision below 3 cm, power below 9 cm). The gripper's power
  // limit, 0.75 × 8 cm, leaves the 7 cm can and the 6 cm box without skeleton grasps, as it should.
  const auto hand = Hand("armar6");
  SkeletonPlanner::Options o;
  o.hypotheses = 4;
  const SkeletonPlanner planner(hand, o);
  for (const auto& [shape, mesh] : Shapes()) {
    const PlannerResult r = planner.Plan(mesh);
    EXPECT_EQ(r.grasps.size(), 4U) << shape << ": " << r.Report();
    for (const Grasp& g : r.grasps) {
      EXPECT_EQ(g.planner, "skeleton");
      EXPECT_TRUE(g.preshape == "power" || g.preshape == "precision") << g.preshape;
    }
    ExpectReclosedInForceClosure(hand, mesh, r.grasps, shape);
  }
  // A hand without the preshapes falls back to "open" and says so.
  const PlannerResult jaw = SkeletonPlanner(Hand("parallel_jaw"), o).Plan(Shapes()[2].second);
  EXPECT_NE(jaw.Report().find("has no preshape 'power': using 'open'"), std::string::npos) << jaw.Report();
  for (const Grasp& g : jaw.grasps) EXPECT_EQ(g.preshape, "open");
}

TEST(SurfacePlanner, SameSeedSameGraspsWhateverTheThreadCount) {
  const auto hand = Hand("armar6");
  const TriangleMesh mesh = Can();
  SurfacePlanner::Options o;
  o.hypotheses = 3;
  const PlannerResult one = SurfacePlanner(hand, o).Plan(mesh);
  const ThreadPool pool(2);
  const PlannerResult two = SurfacePlanner(hand, o).Plan(mesh, &pool);
  o.seed = 2;
  const PlannerResult other = SurfacePlanner(hand, o).Plan(mesh);
  ASSERT_EQ(one.grasps.size(), two.grasps.size());
  EXPECT_EQ(one.attempts, two.attempts);
  for (std::size_t i = 0; i < one.grasps.size(); ++i) {
    EXPECT_TRUE(one.grasps[i].pose_W.isApprox(two.grasps[i].pose_W, 0.0));
    EXPECT_EQ(one.grasps[i].quality, two.grasps[i].quality);
  }
  EXPECT_FALSE(one.grasps.front().pose_W.isApprox(other.grasps.front().pose_W, 1e-6));
}

TEST(SkeletonPlanner, PassesTheSkeletonizersRefusalOn) {
  // The pipeline then falls back to the surface planner.
  const TriangleMesh two = testing::TwoBoxes();
  ExpectThrowWith<InvalidArgument>([&] { SkeletonPlanner(Hand("armar6"), {}).Plan(two); }, {"2 components"});
}

/// Lowest point of the hand's geometry at a pose.
double LowestHandPoint(const hand::HandModel& hand, const Eigen::Isometry3d& tcp, const Eigen::VectorXd& q) {
  TriangleMesh g = hand.GeometryMesh(q, 16);
  const Eigen::Isometry3d base = tcp * hand.tcp().inverse();
  return static_cast<double>((base.cast<float>() * g.vertices.colwise().homogeneous()).row(2).minCoeff());
}

TEST(GeometricFilter, DropsEveryGraspReachingUnderTheTableAndKeepsMostFromAbove) {
  const auto hand = Hand("armar6");
  SurfacePlanner::Options po;
  po.hypotheses = 30;
  const TriangleMesh box = Box();
  PlannerResult planned = SurfacePlanner(hand, po).Plan(box);
  ASSERT_EQ(planned.grasps.size(), 30U) << planned.Report();
  // Top grasps over the box's top face, for the "keeps those from above" half.
  const GraspTrial trial(hand, box, {});
  for (double x : {-0.01, 0.0, 0.01}) {
    for (double roll : {0.0, 1.5708}) {
      Eigen::Matrix3d R;
      R.col(2) = -Eigen::Vector3d::UnitZ();
      R.col(0) = Eigen::Vector3d(std::cos(roll), std::sin(roll), 0);
      R.col(1) = R.col(2).cross(R.col(0));
      const GraspTrial::Result t = trial.Run(Eigen::Vector3d(x, 0, 0.06), R, "power", "test");
      if (t.outcome == TrialOutcome::kAccepted) planned.grasps.push_back(t.grasp);
    }
  }
  GeometricFilter::Options fo;
  fo.reach_cone_deg = 180.0;  // only the table here
  const FilterResult r = GeometricFilter(hand, fo).Run(planned.grasps);
  EXPECT_EQ(r.kept.size() + static_cast<std::size_t>(r.dropped()), planned.grasps.size());
  EXPECT_EQ(r.outside_reach, 0);
  int above = 0;
  int above_kept = 0;
  for (const Grasp& g : planned.grasps) {
    const bool kept = std::any_of(r.kept.begin(), r.kept.end(),
                                  [&](const Grasp& k) { return k.pose_W.isApprox(g.pose_W, 0.0); });
    // The independent check: the tessellated hand, closed at the pose and open along the last 10 cm.
    double lowest = LowestHandPoint(hand, g.pose_W, GraspJointValues(hand, g));
    for (double back = 0.0; back <= 0.1; back += 0.005) {
      Eigen::Isometry3d moved = g.pose_W;
      moved.translation() -= back * g.approach_W();
      lowest = std::min(lowest, LowestHandPoint(hand, moved, hand.JointValues(hand.Preshape(g.preshape))));
    }
    const bool upward = g.approach_W().z() > std::sin(10.0 * std::numbers::pi / 180.0);
    if (kept) {
      EXPECT_GE(lowest, -1e-4) << "kept grasp reaches under the table";
      EXPECT_FALSE(upward);
    } else if (!upward) {
      EXPECT_LT(lowest, 1e-3) << "dropped a grasp that stays above the table";
    }
    if (g.approach_W().z() < -0.7) {
      ++above;
      above_kept += kept;
    }
  }
  ASSERT_GE(above, 3);
  EXPECT_GE(2 * above_kept, above) << above_kept << " of " << above << " top grasps kept";
  // Grasps from straight below are dropped for their direction, whatever else.
  Grasp below = planned.grasps.front();
  below.pose_W.linear() = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  below.pose_W.translation() = Eigen::Vector3d(0, 0, 0.3);  // far above the table, pointing up
  EXPECT_EQ(GeometricFilter(hand, fo).Run({below}).from_below, 0);
  below.pose_W.linear() = Eigen::Matrix3d::Identity();  // approach +z: up
  EXPECT_EQ(GeometricFilter(hand, fo).Run({below}).from_below, 1);
  // The reach cone: approaching toward the robot (−x of W) is out with the default cone.
  Grasp toward = below;
  toward.pose_W.linear() =
      Eigen::AngleAxisd(-std::numbers::pi / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  ASSERT_NEAR(toward.approach_W().x(), -1.0, 1e-12);
  EXPECT_EQ(GeometricFilter(hand, {}).Run({toward}).outside_reach, 1);
  GeometricFilter::Options bad;
  bad.reach_cone_deg = 200;
  ExpectThrowWith<InvalidArgument>([&] { GeometricFilter(hand, bad); },
                                   {"reach_cone_deg = 200; must be in [0, 180]"});
}

TEST(Planning, BestEpsilonGraspOnACylinderSucceedsOnTheTrueMesh) {
  // The parallel jaw on a 5 cm bottle-like cylinder. (The five-finger hand's best baseline grasp on the 7 cm
  // can reaches P_G ≈ 0.6 only: its side power grasps need the palm, and a perturbed pose backed off from the
  // fixed object leaves the palm out; see docs/benchmarks.md.)
  const auto hand = Hand("parallel_jaw");
  const TriangleMesh estimated = meshing::Decimate(
      MeshOf(testing::UprightCylinder(0.025, 0.14),
             Eigen::AlignedBox3d(Eigen::Vector3d(-0.05, -0.05, -0.03), Eigen::Vector3d(0.05, 0.05, 0.17)),
             SeedAt(0.025, 0, 0.07), 0.005),
      3000);
  SkeletonPlanner::Options ko;
  ko.hypotheses = 10;
  SurfacePlanner::Options so;
  so.hypotheses = 10;
  std::vector<Grasp> grasps = SkeletonPlanner(hand, ko).Plan(estimated).grasps;
  const std::vector<Grasp> surface = SurfacePlanner(hand, so).Plan(estimated).grasps;
  grasps.insert(grasps.end(), surface.begin(), surface.end());
  std::vector<Grasp> kept = GeometricFilter(hand, {}).Run(grasps).kept;
  ASSERT_FALSE(kept.empty());
  // The baseline's score is the planner's ε (tests/scoring/scorer_test.cpp checks BaselineScorer says so).
  std::vector<double> epsilon;
  for (const Grasp& g : kept) epsilon.push_back(g.quality);
  scoring::ApplyScoresAndRank(kept, epsilon);
  for (std::size_t i = 1; i < kept.size(); ++i) EXPECT_GE(kept[i - 1].score, kept[i].score);
  for (const Grasp& g : kept) EXPECT_EQ(g.score, g.quality);
  // The true cylinder: analytic, standing on the table.
  TriangleMesh truth = testing::CylinderMeshX(0.025, 0.14, Eigen::Vector3d::Zero(), 96);
  const Eigen::Matrix3f up =
      Eigen::AngleAxisf(-std::numbers::pi_v<float> / 2, Eigen::Vector3f::UnitY()).toRotationMatrix();
  truth.vertices = (up * truth.vertices).colwise() + Eigen::Vector3f(0, 0, 0.07F);
  const meshing::CollisionMesh object(truth);
  const Eigen::Vector3d o = meshing::VolumeCentroid(truth);
  quality::GraspEvaluator::Options eo;
  eo.preshape = kept.front().preshape;
  const quality::GraspEvaluator evaluator(hand, object, o, quality::TorqueScale(truth, o), eo);
  const quality::GraspQuality q = evaluator.Evaluate(kept.front().pose_W, Eigen::Vector4d(0, 0, 1, 0));
  EXPECT_GE(q.p_g, 0.8) << "best grasp (" << kept.front().planner << ", eps " << kept.front().quality
                        << ", approach " << kept.front().approach_W().transpose() << "): P_G " << q.p_g;
}

/// Lowest point above the table z = 0 of the hand's tessellated geometry (HandModel::GeometryMesh), at a TCP
/// pose with joint values q: an oracle independent of the closed-form plane distances the planners use.
double LowestPoint(const hand::HandModel& hand, const Eigen::Isometry3d& tcp_W, const Eigen::VectorXd& q) {
  const TriangleMesh g = hand.GeometryMesh(q, 32);
  const Eigen::Isometry3d base = tcp_W * hand.tcp().inverse();
  double lowest = std::numeric_limits<double>::infinity();
  for (Eigen::Index v = 0; v < g.num_vertices(); ++v)
    lowest = std::min(lowest, (base * g.vertices.col(v).cast<double>()).z());
  return lowest;
}

TEST(TableTop, SmallLowAndTallObjectsGetGraspsWhoseHandStaysAboveTheTable) {
  // Each object alone on the table z = 0, planned with S5's limits while sampling and the table as obstacle,
  // as the pipeline does; every shipped hand.
  struct Object {
    std::string name;
    TriangleMesh mesh;
  };
  const std::vector<Object> objects = {
      {"5.6 cm ball",
       MeshOf([](const Eigen::Vector3d& p) { return 0.028 - (p - Eigen::Vector3d(0, 0, 0.028)).norm(); },
              Eigen::AlignedBox3d(Eigen::Vector3d(-0.04, -0.04, -0.01), Eigen::Vector3d(0.04, 0.04, 0.07)),
              SeedAt(0.028, 0, 0.028), 0.004)},
      {"3 x 9 x 10 cm box lying flat",
       MeshOf(testing::RoundedBox(Eigen::Vector3d(0.09, 0.10, 0.03), 0.003, {0, 0, 0.015}),
              Eigen::AlignedBox3d(Eigen::Vector3d(-0.06, -0.06, -0.01), Eigen::Vector3d(0.06, 0.06, 0.04)),
              SeedAt(0.045, 0, 0.015), 0.004)},
      {"24 cm bottle", meshing::Decimate(MeshOf(testing::UprightCylinder(0.035, 0.24),
                                                Eigen::AlignedBox3d(Eigen::Vector3d(-0.05, -0.05, -0.01),
                                                                    Eigen::Vector3d(0.05, 0.05, 0.26)),
                                                SeedAt(0.035, 0, 0.12), 0.005),
                                         3000)},
  };
  for (const std::string hand_name : {"armar6", "parallel_jaw", "parallel_jaw_wide"}) {
    const auto hand = Hand(hand_name);
    SurfacePlanner::Options o;
    o.hypotheses = 10;
    o.extra_closings = 0;  // the jaw on the box finds none: extra closings would double the test's time
    o.reach = GeometricFilter::Options{};
    o.trial.obstacle_plane = Eigen::Vector4d(0, 0, 1, 0);
    const ThreadPool pool(2);
    for (const Object& object : objects) {
      const std::string what = hand_name + " on the " + object.name;
      const PlannerResult r = SurfacePlanner(hand, o).Plan(object.mesh, &pool);
      const FilterResult kept = GeometricFilter(hand, {}).Run(r.grasps);
      // The box lying flat is 9 cm across at its narrowest and too low for a side grasp: a hand that opens
      // less (parallel_jaw, 8 cm) cannot span it; parallel_jaw_wide, the same pads on 14 cm, can.
      const bool possible = !(object.name.find("box") != std::string::npos && hand.aperture_m() < 0.09);
      if (possible) {
        EXPECT_GE(kept.kept.size(), 10U) << what << ": " << r.Report() << "; " << kept.Report();
      }
      EXPECT_EQ(kept.kept.size(), r.grasps.size()) << what << ": S5 dropped " << kept.Report();
      for (const Grasp& g : r.grasps) {
        EXPECT_GE(LowestPoint(hand, g.pose_W, GraspJointValues(hand, g)), -1e-4) << what << ": closed hand";
        const Eigen::VectorXd open = hand.JointValues(hand.Preshape(g.preshape));
        for (double back = 0.0; back <= 0.05; back += 0.01) {
          Eigen::Isometry3d T = g.pose_W;
          T.translation() -= back * g.approach_W();
          EXPECT_GE(LowestPoint(hand, T, open), -1e-4) << what << ": open hand " << back << " m behind";
        }
      }
    }
  }
}

/// A 7.9 x 11.2 x 1.9 cm sponge (the YCB scan's size, 3 mm edges) lying on the table z = 0.
const TriangleMesh& Sponge() {
  static const TriangleMesh sponge =
      MeshOf(testing::RoundedBox(Eigen::Vector3d(0.079, 0.112, 0.019), 0.003, {0, 0, 0.0095}),
             Eigen::AlignedBox3d(Eigen::Vector3d(-0.05, -0.07, -0.01), Eigen::Vector3d(0.05, 0.07, 0.03)),
             SeedAt(0.0395, 0, 0.0095), 0.003);
  return sponge;
}

/// How many grasps hold the sponge: P_G >= 0.8 over 30 perturbed executions, as the ground truth runs them,
/// with the table in place.
int HeldOnTheSponge(const hand::HandModel& hand, const std::vector<Grasp>& grasps, const ThreadPool& pool) {
  const TriangleMesh& sponge = Sponge();
  const meshing::CollisionMesh object(sponge);
  const Eigen::Vector3d centre = meshing::VolumeCentroid(sponge);
  int held = 0;
  for (const Grasp& g : grasps) {
    quality::GraspEvaluator::Options eo;
    eo.preshape = g.preshape;
    const quality::GraspEvaluator evaluator(hand, object, centre, quality::TorqueScale(sponge, centre), eo);
    if (evaluator.Evaluate(g.pose_W, Eigen::Vector4d(0, 0, 1, 0), &pool).p_g >= 0.8) ++held;
  }
  return held;
}

/// The surface planner on the sponge as the pipeline runs it (top and side hypotheses, S5's reach limits, the
/// table as obstacle), 50 grasps wanted, at most 240 closings.
SurfacePlanner::Options SpongeOnTheTable() {
  SurfacePlanner::Options o;
  o.hypotheses = 50;
  o.max_closings = 240;
  o.extra_closings = 0;
  o.reach = GeometricFilter::Options{};
  o.trial.obstacle_plane = Eigen::Vector4d(0, 0, 1, 0);
  return o;
}

TEST(TableTop, ATiltAboutTheCurlingAxisLetsTheFiveFingerHandPinchASpongeFlatOnTheTable) {
  // The sponge lying on the table: straight down, the five-finger hand's fingertips (9 cm) reach the table
  // beside it while its thumb (7 cm) is still above it, and the wrist rises with the fingers on the table;
  // tilted a few degrees about the fingers' curling axis, thumb side down, both meet the sponge's sides. Top
  // hypotheses only, the table as obstacle.
  const auto hand = Hand("armar6");
  const TriangleMesh& sponge = Sponge();
  SurfacePlanner::Options o;
  o.hypotheses = 10;
  o.top_fraction = 1.0;
  o.max_closings = 200;
  o.extra_closings = 0;
  o.refine_fraction = 0.0;  // the top hypotheses as sampled
  o.trial.obstacle_plane = Eigen::Vector4d(0, 0, 1, 0);
  const ThreadPool pool(2);
  const PlannerResult tilted = SurfacePlanner(hand, o).Plan(sponge, &pool);
  o.top_tilt_max_deg = 0.0;
  const PlannerResult level = SurfacePlanner(hand, o).Plan(sponge, &pool);
  EXPECT_EQ(level.grasps.size(), 0U) << "straight down: " << level.Report();
  ASSERT_EQ(tilted.grasps.size(), 10U) << tilted.Report();
  for (const Grasp& g : tilted.grasps) {
    EXPECT_EQ(g.planner, "top");
    // The approach is tilted from straight down, about the hand's x (the fingers' curling axis) only.
    const Eigen::Vector3d x = g.pose_W.linear().col(0);
    EXPECT_NEAR(x.z(), 0.0, 1e-9) << "x " << x.transpose();
    const double tilt = std::acos(std::clamp(-g.approach_W().z(), -1.0, 1.0));
    EXPECT_GT(tilt, 1.0 * std::numbers::pi / 180) << "approach " << g.approach_W().transpose();
    EXPECT_LE(tilt, 20.0 * std::numbers::pi / 180 + 1e-9) << "approach " << g.approach_W().transpose();
  }
  // Most hold the true sponge: at least half of them.
  EXPECT_GE(HeldOnTheSponge(hand, tilted.grasps, pool), 5) << tilted.Report();
}

TEST(TableTop, OnALowObjectTheTopHypothesesGetTheLargerShareOfTheBudget) {
  // The sponge-sized box again, top and side hypotheses mixed as by default: side hypotheses of the
  // five-finger hand rarely clear the table beside a 1.9 cm object, so the adaptive share gives the top ones
  // more of the same closing budget, and more top grasps are kept than with the share fixed at 0.5.
  const auto hand = Hand("armar6");
  const TriangleMesh& sponge = Sponge();
  SurfacePlanner::Options o = SpongeOnTheTable();
  const ThreadPool pool(2);
  const auto tops = [](const PlannerResult& r) {
    return std::count_if(r.grasps.begin(), r.grasps.end(), [](const Grasp& g) { return g.planner == "top"; });
  };
  const PlannerResult adaptive = SurfacePlanner(hand, o).Plan(sponge, &pool);
  o.adaptive_top_fraction = false;
  const PlannerResult fixed = SurfacePlanner(hand, o).Plan(sponge, &pool);
  EXPECT_EQ(adaptive.closed, 240) << adaptive.Report();
  EXPECT_EQ(fixed.closed, 240) << fixed.Report();
  EXPECT_GT(tops(adaptive), tops(fixed) + 2)
      << "adaptive: " << adaptive.Report() << "\nfixed: " << fixed.Report();
  const auto note = std::find_if(adaptive.notes.begin(), adaptive.notes.end(),
                                 [](const std::string& n) { return n.rfind("top share 0.5 -> ", 0) == 0; });
  ASSERT_NE(note, adaptive.notes.end()) << adaptive.Report();
  EXPECT_GT(std::stod(note->substr(17)), 0.6) << *note;
  for (const std::string& n : fixed.notes) EXPECT_EQ(n.find("top share"), std::string::npos) << n;
}

TEST(TableTop, RefiningKeptGraspsFindsMoreOnASpongeForTheSameClosingsAndTheyHold) {
  // The sponge-sized box, top and side hypotheses as by default, 240 closings: fresh hypotheses rarely hold
  // it, the neighbours of one that does mostly do. With refinement more grasps are kept, every one distinct
  // from the others, most hold the true box, and the result is the same for any thread count.
  const auto hand = Hand("armar6");
  const TriangleMesh& sponge = Sponge();
  SurfacePlanner::Options o = SpongeOnTheTable();
  const ThreadPool pool(3);
  const PlannerResult refined = SurfacePlanner(hand, o).Plan(sponge, &pool);
  const PlannerResult serial = SurfacePlanner(hand, o).Plan(sponge);
  o.refine_fraction = 0.0;
  const PlannerResult fresh = SurfacePlanner(hand, o).Plan(sponge, &pool);
  EXPECT_GE(refined.grasps.size(), fresh.grasps.size() * 3 / 2 + 4)
      << "refined: " << refined.Report() << "\nfresh: " << fresh.Report();
  const auto note = std::find_if(refined.notes.begin(), refined.notes.end(), [](const std::string& n) {
    return n.rfind("refined kept grasps: ", 0) == 0;
  });
  ASSERT_NE(note, refined.notes.end()) << refined.Report();
  for (const std::string& n : fresh.notes) EXPECT_EQ(n.find("refined"), std::string::npos) << n;
  for (std::size_t i = 0; i < refined.grasps.size(); ++i) {
    std::vector<Grasp> others = refined.grasps;
    others.erase(others.begin() + static_cast<std::ptrdiff_t>(i));
    EXPECT_TRUE(IsDistinct(refined.grasps[i], others, o.min_separation_m, o.min_separation_rad)) << i;
  }
  ASSERT_EQ(serial.grasps.size(), refined.grasps.size());
  EXPECT_EQ(serial.outcomes, refined.outcomes);
  for (std::size_t i = 0; i < serial.grasps.size(); ++i) {
    EXPECT_TRUE(serial.grasps[i].pose_W.isApprox(refined.grasps[i].pose_W, 0.0)) << i;
  }
  // Held on the true box by at least as large a share of the grasps as without refinement, less one in ten.
  const auto held = [&](const PlannerResult& r) {
    return static_cast<double>(HeldOnTheSponge(hand, r.grasps, pool)) /
           static_cast<double>(std::max<std::size_t>(1, r.grasps.size()));
  };
  EXPECT_GE(held(refined), held(fresh) - 0.1)
      << "refined: " << refined.Report() << "\nfresh: " << fresh.Report();
  // A box that gives grasps readily (more than refine_below_yield per closing) keeps them as sampled.
  SurfacePlanner::Options easy;
  easy.hypotheses = 20;
  easy.trial.obstacle_plane = Eigen::Vector4d(0, 0, 1, 0);
  const PlannerResult box = SurfacePlanner(hand, easy).Plan(Box(), &pool);
  easy.refine_fraction = 0.0;
  const PlannerResult box_fresh = SurfacePlanner(hand, easy).Plan(Box(), &pool);
  ASSERT_EQ(box.grasps.size(), 20U) << box.Report();
  ASSERT_EQ(box_fresh.grasps.size(), 20U) << box_fresh.Report();
  for (std::size_t i = 0; i < box.grasps.size(); ++i) {
    EXPECT_TRUE(box.grasps[i].pose_W.isApprox(box_fresh.grasps[i].pose_W, 0.0)) << i;
  }
  for (const std::string& n : box.notes) EXPECT_EQ(n.find("refined"), std::string::npos) << n;
}

TEST(TableTop, FewGraspsAfterTheBudgetBuyExtraClosingsThatContinueTheSameSequence) {
  // The sponge-sized box with 120 closings keeps fewer than 20 grasps; with 240 extra closings allowed the
  // planner goes on with the same hypotheses (the grasps of the first budget come first, unchanged) until 20
  // are kept or the extra closings are spent, and says so. A box that gives 20 grasps in its budget does not
  // use them.
  const auto hand = Hand("armar6");
  const TriangleMesh& sponge = Sponge();
  SurfacePlanner::Options o = SpongeOnTheTable();
  o.max_closings = 120;
  o.refine_fraction = 0.0;  // fresh hypotheses only: few kept per closing
  const ThreadPool pool(2);
  const PlannerResult base = SurfacePlanner(hand, o).Plan(sponge, &pool);
  ASSERT_EQ(base.closed, 120) << base.Report();
  ASSERT_LT(base.grasps.size(), 20U) << base.Report();
  o.extra_closings = 240;
  o.enough_grasps = 20;
  const PlannerResult extended = SurfacePlanner(hand, o).Plan(sponge, &pool);
  EXPECT_GT(extended.closed, 120) << extended.Report();
  EXPECT_LE(extended.closed, 360) << extended.Report();
  EXPECT_TRUE(extended.closed == 360 || extended.grasps.size() == 20U) << extended.Report();
  EXPECT_GT(extended.grasps.size(), base.grasps.size()) << extended.Report();
  for (std::size_t i = 0; i < base.grasps.size(); ++i) {
    EXPECT_TRUE(extended.grasps[i].pose_W.isApprox(base.grasps[i].pose_W, 0.0)) << i;
  }
  const auto extra_note = [](const PlannerResult& r) {
    return std::find_if(r.notes.begin(), r.notes.end(),
                        [](const std::string& n) { return n.find("extra closings") != std::string::npos; });
  };
  ASSERT_NE(extra_note(extended), extended.notes.end()) << extended.Report();
  EXPECT_EQ(extra_note(base), base.notes.end()) << base.Report();
  // The 8 cm jaw on a box 10 cm across both ways finds nothing, and gets no extra closings for it.
  const auto jaw = Hand("parallel_jaw");
  const TriangleMesh wide =
      MeshOf(testing::RoundedBox(Eigen::Vector3d(0.10, 0.11, 0.03), 0.003, {0, 0, 0.015}),
             Eigen::AlignedBox3d(Eigen::Vector3d(-0.07, -0.07, -0.01), Eigen::Vector3d(0.07, 0.07, 0.04)),
             SeedAt(0.05, 0, 0.015), 0.004);
  SurfacePlanner::Options j = o;
  j.max_closings = 60;
  const PlannerResult unspannable = SurfacePlanner(jaw, j).Plan(wide, &pool);
  EXPECT_TRUE(unspannable.grasps.empty()) << unspannable.Report();
  EXPECT_EQ(unspannable.closed, 60) << unspannable.Report();
  EXPECT_NE(unspannable.Report().find("no extra closings: the estimate's footprint is 10"), std::string::npos)
      << unspannable.Report();
  SurfacePlanner::Options easy;
  easy.hypotheses = 20;
  easy.max_closings = 400;
  easy.extra_closings = 400;
  easy.trial.obstacle_plane = Eigen::Vector4d(0, 0, 1, 0);
  const PlannerResult box = SurfacePlanner(hand, easy).Plan(Box(), &pool);
  ASSERT_EQ(box.grasps.size(), 20U) << box.Report();
  EXPECT_LE(box.closed, 400) << box.Report();
  EXPECT_EQ(extra_note(box), box.notes.end()) << box.Report();
}

TEST(TableTop, SamplingWithTheReachConeGivesTheSameCandidatesForAnyThreadCount) {
  const auto hand = Hand("armar6");
  SurfacePlanner::Options o;
  o.hypotheses = 6;
  o.reach = GeometricFilter::Options{};
  o.trial.obstacle_plane = Eigen::Vector4d(0, 0, 1, 0);
  const PlannerResult one = SurfacePlanner(hand, o).Plan(Box());
  const ThreadPool pool(3);  // more workers than this machine's 2 CPUs too
  const PlannerResult two = SurfacePlanner(hand, o).Plan(Box(), &pool);
  ASSERT_EQ(one.grasps.size(), 6U) << one.Report();
  ASSERT_EQ(one.grasps.size(), two.grasps.size());
  EXPECT_EQ(one.attempts, two.attempts);
  EXPECT_EQ(one.outcomes, two.outcomes);
  for (std::size_t i = 0; i < one.grasps.size(); ++i) {
    EXPECT_TRUE(one.grasps[i].pose_W.isApprox(two.grasps[i].pose_W, 0.0));
    EXPECT_EQ(one.grasps[i].preshape, two.grasps[i].preshape);
    EXPECT_TRUE(o.reach->Reachable(one.grasps[i].approach_W())) << one.grasps[i].approach_W().transpose();
  }
}

}  // namespace
}  // namespace vhgrasp::planning
