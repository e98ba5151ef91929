#include "vhgrasp/quality/grasp_quality.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <map>
#include <numbers>

#include "test_meshes.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/hand/collision.hpp"

namespace vhgrasp::quality {
namespace {

const std::filesystem::path kHands = std::filesystem::path(VHGRASP_DATA_DIR) / "hands";

struct Scene {
  hand::HandModel hand = hand::HandModel::Load(kHands / "armar6.json");
  Eigen::Vector3d centre{0, 0, 0.0305};
  TriangleMesh mesh = testing::CylinderMeshX(0.03, 0.2, centre);
  meshing::CollisionMesh object{mesh};
  double lambda = TorqueScale(mesh, centre);
};

TEST(GraspEvaluator, GoodCylinderGraspIsClosedAndItsPgDoesNotDependOnThreads) {
  const Scene s;
  const GraspEvaluator evaluator(s.hand, s.object, s.centre, s.lambda, GraspEvaluator::Options{});
  const GraspQuality one = evaluator.Evaluate(Eigen::Isometry3d::Identity());
  const ThreadPool pool(2);
  const GraspQuality two = evaluator.Evaluate(Eigen::Isometry3d::Identity(), std::nullopt, &pool);
  EXPECT_TRUE(one.force_closure);
  EXPECT_GT(one.epsilon, 0.0);
  EXPECT_EQ(one.samples, 30);
  EXPECT_EQ(one.closed, two.closed);
  EXPECT_EQ(one.stopped_by_table, two.stopped_by_table);
  EXPECT_EQ(one.p_g, two.p_g);
  EXPECT_EQ(one.stop, StopReason::kObject);
  std::cout << "[ info ] cylinder power grasp: P_G " << one.p_g << " (" << one.closed << "/30, "
            << one.overshot << " touched nothing, " << one.failed_in_collision << " failed in collision)\n";
  EXPECT_GT(one.p_g, 0.0);
}

TEST(GraspEvaluator, WithoutTheNominalHullPgIsTheSameAndOnlyTheNominalsEpsilonIsLeftOut) {
  // P_G comes from the perturbed executions alone: the nominal's hull (qhull) may be skipped without
  // changing a bit of it. Poses around the cylinder, some in force closure and some not.
  const Scene s;
  GraspEvaluator::Options off;
  off.nominal_hull = false;
  const GraspEvaluator with(s.hand, s.object, s.centre, s.lambda, {});
  const GraspEvaluator without(s.hand, s.object, s.centre, s.lambda, off);
  int in_closure = 0;
  int held = 0;
  for (int k = 0; k < 6; ++k) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(0.3 * k, Eigen::Vector3d::UnitY()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(0.01 * (k - 3), 0.004 * k, 0.0);
    const GraspQuality a = with.Evaluate(T);
    const GraspQuality b = without.Evaluate(T);
    EXPECT_EQ(a.p_g, b.p_g) << "pose " << k;
    EXPECT_EQ(a.closed, b.closed) << "pose " << k;
    EXPECT_EQ(a.failed_in_collision, b.failed_in_collision) << "pose " << k;
    EXPECT_EQ(a.stopped_by_table, b.stopped_by_table) << "pose " << k;
    EXPECT_EQ(a.overshot, b.overshot) << "pose " << k;
    EXPECT_EQ(a.stop, b.stop) << "pose " << k;
    EXPECT_EQ(a.closing.contacts.size(), b.closing.contacts.size()) << "pose " << k;
    EXPECT_FALSE(b.force_closure) << "pose " << k;
    EXPECT_EQ(b.epsilon, 0.0) << "pose " << k;
    in_closure += a.force_closure;
    held += a.p_g > 0.0;
  }
  EXPECT_GT(in_closure, 0);  // the hull ran where it was on, and found closure
  EXPECT_GT(held, 0);        // and some P_G compared is not trivially 0
}

TEST(GraspEvaluator, GraspInFreeAirHasNoContactsAndZeroPg) {
  const Scene s;
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(0, 0, -0.5);
  const GraspQuality q = GraspEvaluator(s.hand, s.object, s.centre, s.lambda, {}).Evaluate(far);
  EXPECT_TRUE(q.closing.contacts.empty());
  EXPECT_FALSE(q.force_closure);
  EXPECT_EQ(q.p_g, 0.0);
  EXPECT_EQ(q.stop, StopReason::kOvershoot);
  EXPECT_EQ(q.overshot, q.samples);
  // The guarded move went from 5 cm behind G to 2 cm past it.
  EXPECT_NEAR(q.approach_distance_m, 0.07, 1e-9);
}

TEST(GraspEvaluator, AHandInsideAClosedMeshStartsInCollision) {
  const Scene s;
  // The five-finger hand at the centre of a closed 40 cm cube crosses no surface: only the inside test sees
  // it, and no free start exists within 10 cm.
  const TriangleMesh cube = testing::BoxMesh(Eigen::Vector3d::Constant(0.40));
  const meshing::CollisionMesh object(cube);
  const GraspQuality q =
      GraspEvaluator(s.hand, object, Eigen::Vector3d::Zero(), TorqueScale(cube, Eigen::Vector3d::Zero()), {})
          .Evaluate(Eigen::Isometry3d::Identity());
  EXPECT_TRUE(q.closing.starts_in_collision);
  EXPECT_EQ(q.stop, StopReason::kStartBlocked);
  EXPECT_EQ(q.p_g, 0.0);
  EXPECT_EQ(q.failed_in_collision, q.samples);
  // The same cube with a face missing is not closed: no inside test, so the hand reads free there.
  TriangleMesh open = cube;
  open.faces.conservativeResize(3, open.faces.cols() - 2);
  const meshing::CollisionMesh open_object(open);
  EXPECT_FALSE(GraspExecutor(s.hand, open_object, {}).inside_test());
  EXPECT_TRUE(GraspExecutor(s.hand, object, {}).inside_test());
}

TEST(GraspEvaluator, TheGuardedMoveMakesTheResultInsensitiveToTheStandOff) {
  const Scene s;
  // The palm under the cylinder (axis x, bottom at z = 0.0005), approaching up (+z); G anywhere within 2 cm
  // before or behind the touch: the hand closes at the same place.
  GraspEvaluator::Options o;
  const GraspEvaluator evaluator(s.hand, s.object, s.centre, s.lambda, o);
  const ThreadPool pool(2);
  std::vector<double> p_g;
  for (double standoff : {-0.01, -0.005, 0.0, 0.005, 0.01}) {
    Eigen::Isometry3d G = Eigen::Isometry3d::Identity();
    G.translation().z() = standoff;
    const GraspQuality q = evaluator.Evaluate(G, std::nullopt, &pool);
    EXPECT_EQ(q.stop, StopReason::kObject) << standoff;
    EXPECT_TRUE(q.force_closure) << standoff;
    p_g.push_back(q.p_g);
  }
  for (double p : p_g) {
    EXPECT_NEAR(p, p_g[2], 0.1);
    EXPECT_GE(p, 0.8);  // the ideal side power grasp on a 6 cm cylinder succeeds from any stand-off
  }
  EXPECT_GE(p_g[2], 0.9);
  // With ±5° of rotation about the contacts' centroid as well (the option; the paper perturbs the position).
  o.rotation_range_deg = 5.0;
  const GraspQuality rotated = GraspEvaluator(s.hand, s.object, s.centre, s.lambda, o)
                                   .Evaluate(Eigen::Isometry3d::Identity(), std::nullopt, &pool);
  std::cout << "[ info ] side power grasp, 6 cm cylinder: P_G " << p_g[0] << " " << p_g[1] << " " << p_g[2]
            << " " << p_g[3] << " " << p_g[4] << " over stand-offs -1 ... +1 cm; with ±5° rotation "
            << rotated.p_g << "\n";
  EXPECT_GE(rotated.p_g, 0.6);
}

TEST(GraspEvaluator, TheTableStopsTheMoveAndOptionsAreChecked) {
  const Scene s;
  // Approaching down (−z) onto the cylinder's top (z = 0.0605) with a plane standing in for a table 1 cm
  // below it: the open fingers, reaching ahead of the palm, meet the plane before the palm meets the top.
  Eigen::Isometry3d G = Eigen::Isometry3d::Identity();
  G.linear() = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();  // z down
  G.translation() = Eigen::Vector3d(0, 0, 0.0615);
  const Eigen::Vector4d table(0, 0, 1, -0.0505);
  const GraspQuality q = GraspEvaluator(s.hand, s.object, s.centre, s.lambda, {}).Evaluate(G, table);
  EXPECT_EQ(q.stop, StopReason::kTable);
  GraspEvaluator::Options bad;
  bad.rotation_range_deg = -1.0;
  testing::ExpectThrowWith<InvalidArgument>(
      [&] { GraspEvaluator(s.hand, s.object, s.centre, s.lambda, bad); }, {"rotation_range_deg = -1"});
  bad = {};
  bad.perturbations = 1000000000;
  testing::ExpectThrowWith<InvalidArgument>(
      [&] { GraspEvaluator(s.hand, s.object, s.centre, s.lambda, bad); }, {"perturbations = 1000000000"});
  bad = {};
  bad.preshape = "fist";
  EXPECT_THROW(GraspEvaluator(s.hand, s.object, s.centre, s.lambda, bad), InvalidArgument);
}

/// A TCP pose above the table's origin at height z, approaching straight down.
Eigen::Isometry3d FromAbove(double z) {
  Eigen::Isometry3d G = Eigen::Isometry3d::Identity();
  G.linear() = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();  // z down
  G.translation() = Eigen::Vector3d(0, 0, z);
  return G;
}

TEST(GraspEvaluator, ATopGraspAcrossAStandingBoxTouchesOverTheOverlapAndSucceeds) {
  // A 8 × 6 × 12 cm box standing on a table (z = 0), grasped from above across its 6 cm side: the palm lands
  // on the 8 × 6 top, the fingers and the thumb close on the two 8 × 12 faces.
  const hand::HandModel hand = hand::HandModel::Load(kHands / "armar6.json");
  const Eigen::Vector3d centre(0, 0, 0.06);
  const TriangleMesh box = testing::BoxMesh(Eigen::Vector3d(0.08, 0.06, 0.12), centre);
  const meshing::CollisionMesh object(box);
  const Eigen::Isometry3d G = FromAbove(0.12);
  const Eigen::Vector4d table(0, 0, 1, 0);
  const ThreadPool pool(2);
  const GraspQuality q =
      GraspEvaluator(hand, object, centre, TorqueScale(box, centre), {}).Evaluate(G, table, &pool);
  EXPECT_EQ(q.stop, StopReason::kObject);
  ASSERT_TRUE(q.force_closure);
  // Contacts over the overlap: the palm's on the top face are the corners of its overlap with it (at
  // least three, spread over the face), not one nearest point; every contact lies on the box's surface
  // with that face's outward normal.
  std::vector<Eigen::Vector3d> palm;
  int sides = 0;
  for (const Contact& c : q.closing.contacts) {
    ASSERT_TRUE(c.normal.has_value());
    if (c.link == "palm") {
      EXPECT_NEAR(c.point.z(), 0.12, 1e-6);
      EXPECT_GT(c.normal->z(), 0.99);
      palm.push_back(c.point);
    } else if (std::abs(std::abs(c.point.y()) - 0.03) < 1e-6) {
      EXPECT_GT(std::abs(c.normal->y()), 0.99) << c.link;
      ++sides;
    }
  }
  ASSERT_GE(palm.size(), 3u);
  double spread = 0.0;
  for (const auto& a : palm) {
    for (const auto& b : palm) spread = std::max(spread, (a - b).norm());
  }
  EXPECT_GT(spread, 0.04);  // across most of the 8 × 6 top
  EXPECT_GE(sides, 2);
  std::cout << "[ info ] top grasp across a standing 8 x 6 x 12 cm box: P_G " << q.p_g << ", "
            << q.closing.contacts.size() << " contacts (" << palm.size() << " of the palm)\n";
  EXPECT_GE(q.p_g, 0.8);
}

TEST(GraspEvaluator, ACompliantWristLetsTheFingertipsSlideAlongTheTableToALowCylinder) {
  // A 5 cm cylinder lying on the table, grasped from above across it in the half-closed precision preshape.
  // The guarded approach stops where the fingertips reach the table, and curling pushes them into it: a
  // wrist that holds stops them there, one that yields (HandModel::wrist_lift_m) lets the hand rise as they
  // curl, so they slide inward along the table onto the cylinder's lower half.
  const hand::HandModel hand = hand::HandModel::Load(kHands / "armar6.json");
  const Eigen::Vector3d centre(0, 0, 0.025);
  const TriangleMesh cylinder = testing::CylinderMeshX(0.025, 0.15, centre);
  const meshing::CollisionMesh object(cylinder);
  const Eigen::Isometry3d G = FromAbove(0.05);
  const Eigen::Vector4d table(0, 0, 1, 0);
  const ThreadPool pool(2);
  std::map<double, GraspQuality> by_lift;
  for (const double lift : {0.0, 0.03}) {
    GraspEvaluator::Options o;
    o.preshape = "precision";
    o.execution.closer.wrist_lift_m = lift;
    const GraspQuality q =
        GraspEvaluator(hand, object, centre, TorqueScale(cylinder, centre), o).Evaluate(G, table, &pool);
    std::cout << "[ info ] top grasp on a lying 5 cm cylinder, wrist lift up to " << lift << " m: rose "
              << q.closing.wrist_lift_m << " m, " << q.closing.contacts.size() << " contacts, P_G " << q.p_g
              << "\n";
    // The hand ends above the table and out of the object, raised by the lift along the table's normal.
    const auto poses = hand.LinkPoses(q.closing.joint_values);
    const Eigen::Isometry3d T_base = q.closing.T_object_tcp * hand.tcp().inverse();
    for (std::size_t l = 0; l < hand.links().size(); ++l) {
      if (hand.links()[l].shapes.empty()) continue;
      EXPECT_GE(hand::LinkPlaneDistance(hand.links()[l], table, T_base * poses[l]), 0.0)
          << hand.links()[l].name;
    }
    EXPECT_FALSE(hand::HandCollision(hand, object).InCollision(T_base, q.closing.joint_values));
    EXPECT_TRUE(q.closing.T_object_tcp.linear().isApprox(G.linear(), 1e-12));  // the lift only translates
    by_lift.emplace(lift, q);
  }
  const GraspQuality& holding = by_lift.at(0.0);
  const GraspQuality& yielding = by_lift.at(0.03);
  EXPECT_EQ(holding.stop, StopReason::kTable);
  EXPECT_EQ(holding.closing.wrist_lift_m, 0.0);
  EXPECT_FALSE(holding.force_closure);
  // Both start where the approach stopped; the yielding hand ends higher by exactly its lift.
  EXPECT_NEAR(
      yielding.closing.T_object_tcp.translation().z() - holding.closing.T_object_tcp.translation().z(),
      yielding.closing.wrist_lift_m, 1e-9);
  EXPECT_GT(yielding.closing.wrist_lift_m, 0.005);
  EXPECT_LE(yielding.closing.wrist_lift_m, 0.03 + 1e-12);
  ASSERT_TRUE(yielding.force_closure);
  int lower_half = 0;
  for (const Contact& c : yielding.closing.contacts) lower_half += c.link != "palm" && c.point.z() < 0.025;
  EXPECT_GE(lower_half, 2);
  EXPECT_GE(yielding.p_g, 0.8);
}

TEST(GraspEvaluator, AStartThatCannotBeFreedWithinTenCentimetresIsAFailure) {
  const Scene s;
  // A 6 cm wide, 30 cm long bar through the palm along the approach: backing off 10 cm never frees the open
  // hand (it crosses the bar's sides all the way).
  const TriangleMesh bar = testing::BoxMesh(Eigen::Vector3d(0.06, 0.06, 0.30));
  const meshing::CollisionMesh object(bar);
  const GraspQuality q =
      GraspEvaluator(s.hand, object, Eigen::Vector3d::Zero(), TorqueScale(bar, Eigen::Vector3d::Zero()), {})
          .Evaluate(Eigen::Isometry3d::Identity());
  EXPECT_TRUE(q.closing.starts_in_collision);
  EXPECT_EQ(q.p_g, 0.0);
  EXPECT_EQ(q.failed_in_collision, q.samples);
  EXPECT_EQ(q.stop, StopReason::kStartBlocked);
}

}  // namespace
}  // namespace vhgrasp::quality
