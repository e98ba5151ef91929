#include "vhgrasp/hand/collision.hpp"

#include <gtest/gtest.h>

#include "test_meshes.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::hand {
namespace {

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
  EXPECT_THROW(CollisionMesh(TriangleMesh{}), InvalidArgument);
}

}  // namespace
}  // namespace vhgrasp::hand
