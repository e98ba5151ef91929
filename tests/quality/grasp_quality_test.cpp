#include "vhgrasp/quality/grasp_quality.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <numbers>

#include "test_util.hpp"

namespace vhgrasp::quality {
namespace {

const std::filesystem::path kHands = std::filesystem::path(VHGRASP_DATA_DIR) / "hands";

TriangleMesh CylinderX(double r, double len, const Eigen::Vector3d& c, int n = 64) {
  TriangleMesh m;
  m.vertices.resize(3, 2 * n + 2);
  for (int i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * i / n;
    for (int e = 0; e < 2; ++e) {
      m.vertices.col(2 * i + e) =
          (c + Eigen::Vector3d((e ? 0.5 : -0.5) * len, r * std::cos(a), r * std::sin(a))).cast<float>();
    }
  }
  m.vertices.col(2 * n) = (c - Eigen::Vector3d(0.5 * len, 0, 0)).cast<float>();
  m.vertices.col(2 * n + 1) = (c + Eigen::Vector3d(0.5 * len, 0, 0)).cast<float>();
  m.faces.resize(3, 4 * n);
  for (int i = 0; i < n; ++i) {
    const int a0 = 2 * i, a1 = 2 * i + 1, b0 = 2 * ((i + 1) % n), b1 = 2 * ((i + 1) % n) + 1;
    m.faces.col(4 * i) << a0, b0, b1;
    m.faces.col(4 * i + 1) << a0, b1, a1;
    m.faces.col(4 * i + 2) << 2 * n, b0, a0;
    m.faces.col(4 * i + 3) << 2 * n + 1, a1, b1;
  }
  return m;
}

struct Scene {
  hand::HandModel hand = hand::HandModel::Load(kHands / "armar6.json");
  Eigen::Vector3d centre{0, 0, 0.0305};
  TriangleMesh mesh = CylinderX(0.03, 0.2, centre);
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
  TriangleMesh box;
  box.vertices.resize(3, 8);
  for (int k = 0; k < 8; ++k) {
    box.vertices.col(k) =
        (0.12 * (Eigen::Vector3d((k & 1), (k >> 1) & 1, (k >> 2) & 1) - Eigen::Vector3d::Constant(0.5)))
            .cast<float>();
  }
  box.faces.resize(3, 12);
  box.faces << 0, 0, 4, 4, 0, 0, 2, 2, 0, 0, 1, 1,  //
      2, 3, 5, 7, 1, 5, 7, 6, 4, 6, 3, 7,           //
      3, 1, 7, 6, 5, 4, 3, 7, 6, 2, 7, 5;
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
