#include "vhgrasp/sim/primitive_scene.hpp"

#include <gtest/gtest.h>

#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::sim {
namespace {

TEST(PrimitiveScene, RayHitsBoxCylinderAndRectangleAtAnalyticDistances) {
  PrimitiveScene scene;
  Eigen::Isometry3d box = Eigen::Isometry3d::Identity();
  scene.AddBox(box, Eigen::Vector3d(0.2, 0.4, 0.6));
  EXPECT_NEAR(scene.Intersect(Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d::UnitX()), 0.9, 1e-12);
  EXPECT_NEAR(scene.Intersect(Eigen::Vector3d(0, 0, 2), -Eigen::Vector3d::UnitZ()), 1.7, 1e-12);
  EXPECT_LT(scene.Intersect(Eigen::Vector3d(-1, 0.3, 0), Eigen::Vector3d::UnitX()), 0.0);  // passes beside it

  PrimitiveScene cyl;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0, 0, 1);
  cyl.AddCylinder(pose, 0.1, 0.4);
  EXPECT_NEAR(cyl.Intersect(Eigen::Vector3d(-1, 0, 1), Eigen::Vector3d::UnitX()), 0.9, 1e-12);     // side
  EXPECT_NEAR(cyl.Intersect(Eigen::Vector3d(0.05, 0, 3), -Eigen::Vector3d::UnitZ()), 1.8, 1e-12);  // cap
  // A ray at y = 0.06 meets the side at x = -sqrt(0.1² - 0.06²) = -0.08.
  EXPECT_NEAR(cyl.Intersect(Eigen::Vector3d(-1, 0.06, 1), Eigen::Vector3d::UnitX()), 0.92, 1e-12);

  PrimitiveScene rect;
  rect.AddRectangle(Eigen::Isometry3d::Identity(), 1.0, 2.0);
  const Eigen::Vector3d d = Eigen::Vector3d(0.3, 0, -1).normalized();
  EXPECT_NEAR(rect.Intersect(Eigen::Vector3d(0, 0, 1), d), std::sqrt(1.09), 1e-12);
  EXPECT_LT(rect.Intersect(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 1.1, -1).normalized()), 0.0);
}

TEST(PrimitiveScene, LookAtGivesAnOpticalFrameAimedAtTheTarget) {
  const Eigen::Isometry3d T = LookAt(Eigen::Vector3d(-1, 0, 1), Eigen::Vector3d(0, 0, 0));
  EXPECT_TRUE((T.linear().transpose() * T.linear()).isIdentity(1e-12));
  EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-12);
  EXPECT_TRUE(T.linear().col(2).isApprox(Eigen::Vector3d(1, 0, -1).normalized()));
  EXPECT_LT(T.linear().col(1).z(), 0.0);  // image y points down
  EXPECT_THROW(LookAt(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 0)), InvalidArgument);
}

TEST(PrimitiveScene, NoiseFreeRenderLiesOnTheSurfacesAndIsSeeded) {
  PrimitiveScene::RenderOptions r;
  r.camera.width = 64;
  r.camera.height = 48;
  r.camera.fx = r.camera.fy = 52.5;
  r.camera.cx = 31.5;
  r.camera.cy = 23.5;
  const PrimitiveScene scene = PrimitiveScene::TableTop();
  const RenderedScene out = scene.Render(r);
  ASSERT_GT(out.cloud_C.size(), 64 * 48 / 2);
  for (Eigen::Index i = 0; i < out.cloud_C.size(); ++i) {
    // Re-cast the ray through each point: the first hit must be the point itself.
    const Eigen::Vector3d p_S = out.T_SC * out.cloud_C.points.col(i).cast<double>();
    const Eigen::Vector3d o = out.T_SC.translation();
    const double t = scene.Intersect(o, (p_S - o).normalized());
    ASSERT_NEAR(t, (p_S - o).norm(), 1e-5);
  }
  r.depth_noise_m = 0.01;
  r.outlier_fraction = 0.1;
  const RenderedScene a = scene.Render(r);
  const RenderedScene b = scene.Render(r);
  EXPECT_EQ(a.cloud_C.points, b.cloud_C.points);
  EXPECT_GT(a.outliers, 0u);
  r.seed = 2;
  EXPECT_NE(scene.Render(r).cloud_C.points, a.cloud_C.points);
}

}  // namespace
}  // namespace vhgrasp::sim
