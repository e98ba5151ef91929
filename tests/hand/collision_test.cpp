#include "vhgrasp/hand/collision.hpp"

#include <gtest/gtest.h>
#include <limits>
#include "vhgrasp/core/closest_points.hpp"
#include "vhgrasp/core/random.hpp"

#include <random>

#include "test_meshes.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::hand {
namespace {

using meshing::CollisionMesh;

TEST(HandCollision, ParallelJawAroundACubeHasAnalyticDistancesAndNormals) {
  const HandModel jaw =
      HandModel::Load(std::filesystem::path(VHGRASP_DATA_DIR) / "hands" / "parallel_jaw.json");
  const CollisionMesh cube(testing::BoxMesh(Eigen::Vector3d::Constant(0.05),
                                            Eigen::Vector3d(0, 0, 0.03)));  // just above the gripper's base
  const HandCollision collision(jaw, cube);
  // The open gripper straddles a 5 cm cube between its pads: the pads' inner faces are 4 cm from the centre,
  // the cube's faces 2.5 cm: 1.5 cm apart.
  const Eigen::VectorXd open = jaw.JointValues(jaw.Preshape("open"));
  EXPECT_FALSE(collision.InCollision(Eigen::Isometry3d::Identity(), open));
  const LinkDistance left = collision.Distance(1, Eigen::Isometry3d::Identity(), open);
  EXPECT_FALSE(left.colliding);
  EXPECT_NEAR(left.distance_m, 0.015, 1e-6);
  EXPECT_NEAR(left.point_on_object.y(), -0.025, 1e-6);
  ASSERT_GE(left.face, 0);
  EXPECT_TRUE(
      cube.FaceNormal(left.face).isApprox(Eigen::Vector3d(0, -1, 0), 1e-9));  // outward, toward the pad
  // Closed by 2 cm per jaw the pads are inside the cube.
  const Eigen::VectorXd closed = jaw.JointValues({0.02});
  EXPECT_TRUE(collision.InCollision(Eigen::Isometry3d::Identity(), closed));
  EXPECT_TRUE(collision.LinkInCollision(2, Eigen::Isometry3d::Identity(), closed));
  EXPECT_TRUE(collision.Distance(2, Eigen::Isometry3d::Identity(), closed).colliding);
  // Moved 10 cm away along x nothing touches; the base's bottom (z = −3 cm) is below a table at z = −2 cm.
  Eigen::Isometry3d away = Eigen::Isometry3d::Identity();
  away.translation() = Eigen::Vector3d(0.1, 0, 0);
  EXPECT_FALSE(collision.InCollision(away, closed));
  EXPECT_TRUE(collision.BelowPlane(Eigen::Vector4d(0, 0, 1, 0.02), away, closed));
  EXPECT_FALSE(collision.BelowPlane(Eigen::Vector4d(0, 0, 1, 0.04), away, closed));
}

TEST(HandCollision, CapsuleDistancesMatchSampledAxisAndBoundsHoldWithinTheirFactor) {
  // Oracle: a capsule's distance is the smallest distance of its axis points less its radius, here from 401
  // axis samples through CollisionMesh::PointDistance (FCL's sphere–triangle path, not the capsule leaf).
  const HandModel hand = HandModel::Load(std::filesystem::path(VHGRASP_DATA_DIR) / "hands" / "armar6.json");
  const CollisionMesh cylinder(testing::CylinderMeshX(0.03, 0.2, Eigen::Vector3d(0, 0, 0.04), 96));
  const HandCollision collision(hand, cylinder);
  const Eigen::VectorXd q = hand.JointValues(hand.Preshape("open"));
  const auto poses = hand.LinkPoses(q);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 40; ++trial) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(0.6 * u(rng), Eigen::Vector3d::UnitX()).toRotationMatrix() *
                 Eigen::AngleAxisd(0.6 * u(rng), Eigen::Vector3d::UnitY()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(0.05 * u(rng), 0.02 * u(rng), -0.035 + 0.02 * u(rng));
    for (int link = 1; link < static_cast<int>(hand.links().size()); ++link) {
      const Shape& s = hand.links()[static_cast<std::size_t>(link)].shapes.front();
      ASSERT_EQ(s.type, Shape::Type::kCapsule);
      const LinkDistance exact = collision.Distance(link, T, q);
      if (exact.colliding) continue;
      const Eigen::Isometry3d T_shape = T * poses[static_cast<std::size_t>(link)] * s.pose;
      double oracle = std::numeric_limits<double>::infinity();
      for (int i = 0; i <= 400; ++i) {
        const Eigen::Vector3d p = T_shape * Eigen::Vector3d(0, 0, (i / 400.0 - 0.5) * s.length_m);
        oracle = std::min(oracle, cylinder.PointDistance(p).distance_m - s.radius_m);
      }
      EXPECT_NEAR(exact.distance_m, oracle, 3e-5) << "trial " << trial << " link " << link;
      EXPECT_TRUE(exact.exact);
      // StepDistance: exact for a link last seen near, a bound for one never queried unless it is close.
      double last = 0.0;
      EXPECT_TRUE(collision.StepDistance(link, T, q, {}, last).exact);
      EXPECT_EQ(last, exact.distance_m);
      double never = std::numeric_limits<double>::quiet_NaN();
      const LinkDistance step = collision.StepDistance(link, T, q, {}, never);
      const HandCollision::StepQuery defaults;
      if (step.exact) {  // only when its bound came within exact_within_m
        EXPECT_LE(step.distance_m, (1.0 + defaults.far_relative_error) * defaults.exact_within_m);
      } else {
        EXPECT_GT(step.distance_m, defaults.exact_within_m);
      }
      EXPECT_NEAR((exact.point_on_link - exact.point_on_object).norm(), exact.distance_m, 1e-9);
      for (const double e : {0.25, 0.5, 1.0}) {
        const LinkDistance bound = collision.Distance(link, T, q, e);
        EXPECT_FALSE(bound.exact);
        EXPECT_LE(bound.distance_m, exact.distance_m + 1e-12);
        EXPECT_GE(bound.distance_m, exact.distance_m / (1.0 + e) - 1e-12);
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 200);
  EXPECT_THROW(collision.Distance(1, Eigen::Isometry3d::Identity(), q, -0.1), InvalidArgument);
}

TEST(HandCollision, PlaneDistanceIsTheLowestPointOfTheTessellatedHand) {
  // Oracle: the lowest vertex of the hand's tessellated geometry (HandModel::GeometryMesh, 96 segments: its
  // vertices lie on the shapes, at most ~2e-5 m above the true lowest point) over random poses, joint values
  // and plane normals, for both hands (boxes, capsules).
  for (const char* name : {"armar6.json", "parallel_jaw.json"}) {
    const HandModel hand = HandModel::Load(std::filesystem::path(VHGRASP_DATA_DIR) / "hands" / name);
    Rng rng(11, 0);
    for (int trial = 0; trial < 30; ++trial) {
      Eigen::VectorXd q(static_cast<Eigen::Index>(hand.joints().size()));
      for (std::size_t j = 0; j < hand.joints().size(); ++j)
        q(static_cast<Eigen::Index>(j)) = rng.Uniform(hand.joints()[j].lower, hand.joints()[j].upper);
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = Eigen::Quaterniond(rng.Normal(), rng.Normal(), rng.Normal(), rng.Normal())
                       .normalized()
                       .toRotationMatrix();
      T.translation() =
          Eigen::Vector3d(rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1));
      const Eigen::Vector3d n =
          Eigen::Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1)).normalized();
      const Eigen::Vector4d plane(n.x(), n.y(), n.z(), rng.Uniform(-0.05, 0.05));
      const TriangleMesh g = hand.GeometryMesh(q, 96);
      double oracle = std::numeric_limits<double>::infinity();
      for (Eigen::Index v = 0; v < g.num_vertices(); ++v)
        oracle = std::min(oracle, n.dot(T * g.vertices.col(v).cast<double>()) + plane[3]);
      const auto poses = hand.LinkPoses(q);
      double lowest = std::numeric_limits<double>::infinity();
      for (std::size_t l = 0; l < hand.links().size(); ++l)
        lowest = std::min(lowest, LinkPlaneDistance(hand.links()[l], plane, T * poses[l]));
      EXPECT_LE(lowest, oracle + 1e-6) << name << " trial " << trial;
      EXPECT_GE(lowest, oracle - 5e-5) << name << " trial " << trial;
      // HandBelowPlane agrees on either side of the lowest point.
      EXPECT_TRUE(HandBelowPlane(hand, plane - Eigen::Vector4d(0, 0, 0, lowest + 1e-6), T, q));
      EXPECT_FALSE(HandBelowPlane(hand, plane - Eigen::Vector4d(0, 0, 0, lowest - 1e-6), T, q));
    }
  }
}

}  // namespace
}  // namespace vhgrasp::hand
