#include "vhgrasp/quality/grasp_quality.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <numbers>

#include "test_meshes.hpp"
#include "test_util.hpp"

namespace vhgrasp::quality {
namespace {

const std::filesystem::path kHands = std::filesystem::path(VHGRASP_DATA_DIR) / "hands";

struct Scene {
  hand::HandModel hand = hand::HandModel::Load(kHands / "armar6.json");
  Eigen::Vector3d centre{0, 0, 0.0305};
  TriangleMesh mesh = testing::CylinderMeshX(0.03, 0.2, centre);
  hand::CollisionMesh object{mesh};
  double lambda = TorqueScale(mesh, centre);
};

TEST(GraspEvaluator, GoodCylinderGraspIsClosedAndItsPgDoesNotDependOnThreads) {
  const Scene s;
  GraspEvaluator::Options o;
  o.threads = 1;
  const GraspQuality one =
      GraspEvaluator(s.hand, s.object, s.centre, s.lambda, o).Evaluate(Eigen::Isometry3d::Identity());
  o.threads = 2;
  const GraspQuality two =
      GraspEvaluator(s.hand, s.object, s.centre, s.lambda, o).Evaluate(Eigen::Isometry3d::Identity());
  EXPECT_TRUE(one.force_closure);
  EXPECT_GT(one.epsilon, 0.0);
  EXPECT_EQ(one.samples, 30);
  EXPECT_EQ(one.closed, two.closed);
  EXPECT_EQ(one.retreated, two.retreated);
  EXPECT_EQ(one.p_g, two.p_g);
  std::cout << "[ info ] cylinder power grasp: P_G " << one.p_g << " (" << one.closed << "/30, "
            << one.retreated << " retreated, " << one.failed_in_collision << " failed in collision)\n";
  EXPECT_GT(one.p_g, 0.0);
}

TEST(GraspEvaluator, GraspInFreeAirHasNoContactsAndZeroPg) {
  const Scene s;
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(0, 0, -0.5);
  const GraspQuality q = GraspEvaluator(s.hand, s.object, s.centre, s.lambda, {}).Evaluate(far);
  EXPECT_TRUE(q.closing.contacts.empty());
  EXPECT_FALSE(q.force_closure);
  EXPECT_EQ(q.p_g, 0.0);
}

TEST(GraspEvaluator, PalmEnclosedByTheObjectIsNotRetreatedIntoASuccess) {
  const Scene s;
  // A 12 cm box enclosing the whole open hand's palm: 3 cm of retreat cannot free it.
  const TriangleMesh box = testing::BoxMesh(Eigen::Vector3d::Constant(0.12));
  const hand::CollisionMesh object(box);
  const GraspQuality q =
      GraspEvaluator(s.hand, object, Eigen::Vector3d::Zero(), TorqueScale(box, Eigen::Vector3d::Zero()), {})
          .Evaluate(Eigen::Isometry3d::Identity());
  EXPECT_TRUE(q.closing.starts_in_collision);
  EXPECT_EQ(q.p_g, 0.0);
  EXPECT_EQ(q.failed_in_collision, q.samples);
  EXPECT_EQ(q.retreated, q.samples);
}

}  // namespace
}  // namespace vhgrasp::quality
