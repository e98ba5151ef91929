#include "vhgrasp/hand/closer.hpp"

#include <gtest/gtest.h>

#include <limits>

#include <cmath>
#include <numbers>
#include <set>

#include "test_meshes.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
#include "vhgrasp/quality/force_closure.hpp"

namespace vhgrasp::hand {
namespace {

using meshing::CollisionMesh;

const std::filesystem::path kHands = std::filesystem::path(VHGRASP_DATA_DIR) / "hands";

double Lambda(const TriangleMesh& m, const Eigen::Vector3d& o) { return quality::TorqueScale(m, o); }

TEST(Closer, TestMeshesAreClosedAndOutward) {
  const TriangleMesh cyl = testing::CylinderMeshX(0.03, 0.2, Eigen::Vector3d::Zero());
  EXPECT_TRUE(meshing::IsWatertight(cyl));
  EXPECT_GT(meshing::SignedVolume(cyl), 0.0);
  EXPECT_GT(meshing::SignedVolume(testing::BoxMesh(Eigen::Vector3d::Constant(0.05), Eigen::Vector3d::Zero())),
            0.0);
}

TEST(Closer, ParallelJawAcrossACubeTouchesBothFacesOverTheirOverlapAndIsInForceClosure) {
  const HandModel jaw = HandModel::Load(kHands / "parallel_jaw.json");
  // A 5 cm cube whose centre is at the TCP (2 cm above the base), pads closing along y.
  const TriangleMesh cube =
      testing::BoxMesh(Eigen::Vector3d::Constant(0.05), Eigen::Vector3d(0, 0, 0.025 + 0.001));
  const CollisionMesh object(cube);
  Eigen::Isometry3d tcp = Eigen::Isometry3d::Identity();
  tcp.translation() = Eigen::Vector3d(0, 0, 0.02);
  const ClosingResult r = Closer(jaw).Close(object, tcp);
  ASSERT_FALSE(r.starts_in_collision);
  // Each jaw stops 1.5 cm in (4 cm − 2.5 cm), to within the contact distance.
  EXPECT_NEAR(r.joint_values(0), 0.015, 0.001);
  EXPECT_NEAR(r.joint_values(1), 0.015, 0.001);
  std::multiset<std::string> links;
  for (const auto& c : r.contacts) {
    links.insert(c.link);
    EXPECT_NEAR(std::abs(c.point.y()), 0.025, 1e-6);
    EXPECT_NEAR(std::abs(c.normal->y()), 1.0, 1e-9);
  }
  EXPECT_GE(links.count("left_pad"), 3u);
  EXPECT_GE(links.count("right_pad"), 3u);
  const Eigen::Vector3d o(0, 0, 0.026);
  const auto fc = quality::EvaluateForceClosure(r.contacts, o, Lambda(cube, o), jaw.friction());
  EXPECT_TRUE(fc.force_closure);
  EXPECT_TRUE(fc.lp_force_closure);
  // And with point contacts (no torsion) the spread of the pad contacts alone still closes the grasp.
  FrictionModel point = jaw.friction();
  point.model = ContactModel::kPoint;
  EXPECT_TRUE(quality::EvaluateForceClosure(r.contacts, o, Lambda(cube, o), point).force_closure);
}

TEST(Closer, FiveFingerHandAroundACylinderFromTheSideTouchesWithThreeFingersAndCloses) {
  const HandModel hand = HandModel::Load(kHands / "armar6.json");
  // A 6 cm cylinder along the palm's x axis, resting against the palm (0.5 mm off, within the contact
  // distance): a power grasp, in which the palm pushes back against the fingers.
  const TriangleMesh cylinder = testing::CylinderMeshX(0.03, 0.2, Eigen::Vector3d(0, 0, 0.0305));
  const CollisionMesh object(cylinder);
  const ClosingResult r = Closer(hand).Close(object, Eigen::Isometry3d::Identity());
  ASSERT_FALSE(r.starts_in_collision);
  std::set<std::string> fingers;
  for (const auto& c : r.contacts) {
    if (c.link != "palm") fingers.insert(c.link.substr(0, c.link.find('_')));
    // Every contact lies on the cylinder's surface with the outward radial normal.
    const Eigen::Vector3d radial(0, c.point.y(), c.point.z() - 0.0305);
    EXPECT_NEAR(radial.norm(), 0.03, 0.0015) << c.link;
    EXPECT_GT(c.normal->dot(radial.normalized()), 0.95) << c.link;
  }
  EXPECT_GE(fingers.size(), 3u);
  const Eigen::Vector3d o(0, 0, 0.0305);
  const auto fc = quality::EvaluateForceClosure(r.contacts, o, Lambda(cylinder, o), hand.friction());
  EXPECT_TRUE(fc.force_closure);
  EXPECT_TRUE(fc.lp_force_closure);
  // Touching, not penetrating.
  const HandCollision collision(hand, object);
  EXPECT_FALSE(collision.InCollision(Eigen::Isometry3d::Identity() * hand.tcp().inverse(), r.joint_values));
  // Deterministic.
  const ClosingResult again = Closer(hand).Close(object, Eigen::Isometry3d::Identity());
  EXPECT_EQ(again.joint_values, r.joint_values);
  EXPECT_EQ(again.contacts.size(), r.contacts.size());
}

TEST(Closer, FreeAirClosesFullyWithoutContactsAndAPoseInsideStartsInCollision) {
  const HandModel hand = HandModel::Load(kHands / "armar6.json");
  const TriangleMesh cylinder = testing::CylinderMeshX(0.03, 0.2, Eigen::Vector3d(0, 0, 0.035));
  const CollisionMesh object(cylinder);
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(0, 0, -1.0);
  const ClosingResult air = Closer(hand).Close(object, far);
  EXPECT_FALSE(air.starts_in_collision);
  EXPECT_TRUE(air.contacts.empty());
  EXPECT_NEAR(air.joint_values.maxCoeff(), 1.6, 1e-12);
  Eigen::Isometry3d inside = Eigen::Isometry3d::Identity();
  inside.translation() = Eigen::Vector3d(0, 0, 0.035);
  const ClosingResult r = Closer(hand).Close(object, inside);
  EXPECT_TRUE(r.starts_in_collision);
  EXPECT_TRUE(r.contacts.empty());
  // Above the object but below a table plane: also a start in collision.
  const ClosingResult table = Closer(hand).Close(object, far, Eigen::Vector4d(0, 0, 1, 0.5));
  EXPECT_TRUE(table.starts_in_collision);
  Closer::Options bad;
  bad.max_step_rad = 1.5;
  EXPECT_THROW(Closer(hand, bad), InvalidArgument);
  Closer::Options loose;
  loose.far_relative_error = -0.5;
  testing::ExpectThrowWith<InvalidArgument>([&] { Closer(hand, loose); }, {"far_relative_error", "-0.5"});
  Closer::Options nan_far;
  nan_far.far_distance_m = std::numeric_limits<double>::quiet_NaN();
  testing::ExpectThrowWith<InvalidArgument>([&] { Closer(hand, nan_far); }, {"far_distance_m"});
}

TEST(Closer, LooseBoundsForFarLinksCloseLikeExactQueries) {
  // The fast path (far links queried for a bound within a factor) against every query exact, on poses around
  // a cylinder: the same links touch, every joint within the contact resolution, the same force closure.
  const HandModel hand = HandModel::Load(kHands / "armar6.json");
  const TriangleMesh cylinder = testing::CylinderMeshX(0.03, 0.2, Eigen::Vector3d(0, 0, 0.0305), 128);
  const CollisionMesh object(cylinder);
  Closer::Options exact_options;
  exact_options.far_relative_error = 0.0;
  const Closer fast(hand);
  const Closer exact(hand, exact_options);
  const Eigen::Vector3d o(0, 0, 0.0305);
  int closed = 0;
  for (int i = 0; i < 12; ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(0.05 * (i % 4 - 1.5), Eigen::Vector3d::UnitY()).toRotationMatrix() *
                 Eigen::AngleAxisd(0.04 * (i / 4 - 1), Eigen::Vector3d::UnitX()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(0.004 * (i % 3 - 1), 0.003 * (i % 5 - 2), -0.005 - 0.002 * (i % 2));
    const ClosingResult a = fast.Close(object, T);
    const ClosingResult b = exact.Close(object, T);
    ASSERT_EQ(a.starts_in_collision, b.starts_in_collision) << "pose " << i;
    if (a.starts_in_collision) continue;
    // A link stops between half the contact distance and all of it: 1 mm at ≥ 4.5 cm from the knuckle is
    // 0.022 rad at most.
    EXPECT_LE((a.joint_values - b.joint_values).cwiseAbs().maxCoeff(), 0.025) << "pose " << i;
    std::set<std::string> la, lb;
    for (const auto& c : a.contacts) la.insert(c.link);
    for (const auto& c : b.contacts) lb.insert(c.link);
    EXPECT_EQ(la, lb) << "pose " << i;
    EXPECT_LT(a.distance_queries, 2 * b.distance_queries);
    const auto fa = quality::EvaluateForceClosure(a.contacts, o, Lambda(cylinder, o), hand.friction());
    const auto fb = quality::EvaluateForceClosure(b.contacts, o, Lambda(cylinder, o), hand.friction());
    EXPECT_EQ(fa.force_closure, fb.force_closure) << "pose " << i;
    ++closed;
  }
  EXPECT_GE(closed, 8);
}

}  // namespace
}  // namespace vhgrasp::hand
