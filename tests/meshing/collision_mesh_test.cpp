// Tests of src/meshing/collision_mesh.cpp.
#include "vhgrasp/meshing/collision_mesh.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "test_meshes.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/closest_points.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/meshing/decimate.hpp"

namespace vhgrasp::meshing {
namespace {

TEST(CollisionMesh, RefusesAMeshWithoutFaces) {
  EXPECT_THROW(CollisionMesh(TriangleMesh{}), InvalidArgument);
}

TEST(CollisionMesh, PointDistanceMatchesBruteForceOnADecimatedMarchingCubesMesh) {
  // The 3000-face decimated mesh of a rounded 6 × 8 × 12 cm box: FCL's GJK with a tiny sphere for the point
  // had read "colliding" with a nonsense nearest point for every query on it. The oracle: the closest point
  // over every triangle.
  Eigen::Matrix3Xd seed(3, 1);
  seed << 0.03, 0.0, 0.06;
  const TriangleMesh box = Decimate(
      testing::MeshOf(
          testing::RoundedBox(Eigen::Vector3d(0.06, 0.08, 0.12), 0.005, {0, 0, 0.06}),
          Eigen::AlignedBox3d(Eigen::Vector3d(-0.06, -0.07, -0.03), Eigen::Vector3d(0.06, 0.07, 0.15)), seed,
          0.005),
      3000);
  const CollisionMesh object(box);
  Rng rng(5);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p(rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1), rng.Uniform(-0.05, 0.2));
    double best = std::numeric_limits<double>::infinity();
    for (Eigen::Index f = 0; f < box.faces.cols(); ++f) {
      const ClosestPoints c = ClosestPointsPointTriangle(p, box.vertices.col(box.faces(0, f)).cast<double>(),
                                                         box.vertices.col(box.faces(1, f)).cast<double>(),
                                                         box.vertices.col(box.faces(2, f)).cast<double>());
      best = std::min(best, c.distance);
    }
    const SurfaceDistance d = object.PointDistance(p);
    EXPECT_NEAR(d.distance_m, best, 1e-7) << p.transpose();
    EXPECT_NEAR((d.point_on_mesh - p).norm(), best, 1e-7) << p.transpose();
    ASSERT_GE(d.face, 0);
  }
}

}  // namespace
}  // namespace vhgrasp::meshing
