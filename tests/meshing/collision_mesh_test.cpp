// Tests of src/meshing/collision_mesh.cpp.
#include "vhgrasp/meshing/collision_mesh.hpp"

#include <fcl/geometry/shape/cylinder.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <type_traits>

#include "meshing/fcl_mesh.hpp"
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
    // Bounded: the same answer when the surface is within the bound, nothing when it is beyond.
    const SurfaceDistance within = object.PointDistance(p, best * 1.01 + 1e-6);
    EXPECT_EQ(within.face, d.face) << p.transpose();
    EXPECT_EQ(within.distance_m, d.distance_m) << p.transpose();
    EXPECT_EQ(within.point_on_mesh, d.point_on_mesh) << p.transpose();
    const SurfaceDistance beyond = object.PointDistance(p, best * 0.99 - 1e-6);
    EXPECT_EQ(beyond.face, -1) << p.transpose();
    EXPECT_EQ(beyond.distance_m, std::numeric_limits<double>::infinity()) << p.transpose();
  }
  EXPECT_THROW(object.PointDistance(Eigen::Vector3d::Zero(), std::nan("")), InvalidArgument);
}

/// A random rotation and a translation within 10 cm.
fcl::Transform3d RandomPose(Rng& rng) {
  Eigen::Vector4d q;  // filled in order: the arguments of one call are evaluated in no fixed order
  for (int k = 0; k < 4; ++k) q(k) = rng.Normal();
  Eigen::Vector3d t;
  for (int k = 0; k < 3; ++k) t(k) = rng.Uniform(-0.1, 0.1);
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.linear() = Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized().toRotationMatrix();
  T.translation() = t;
  return T;
}

TEST(CollisionMesh, ClosedFormShapeBoundsHoldTheShapeAndNothingMuchBeyond) {
  // The bounding volumes MeshShapeDistance builds instead of FCL's fit: every point of the shape (sampled
  // just inside its surface) is inside the RSS, points just outside the capsule and the sphere, and beyond
  // the box's thinnest side, are not.
  Rng rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const fcl::Transform3d T = RandomPose(rng);
    const double radius = rng.Uniform(0.005, 0.02), length = rng.Uniform(0.0, 0.06);
    const fcl::Capsuled capsule(radius, length);
    const fcl::Sphered sphere(rng.Uniform(0.001, 0.03));
    Eigen::Vector3d side;
    for (int k = 0; k < 3; ++k) side(k) = rng.Uniform(0.01, 0.1);
    const fcl::Boxd box(side);
    const auto cb = detail::ExactBoundingVolume(capsule, T);
    const auto sb = detail::ExactBoundingVolume(sphere, T);
    const auto bb = detail::ExactBoundingVolume(box, T);
    ASSERT_TRUE(cb && sb && bb);
    EXPECT_FALSE(detail::ExactBoundingVolume(fcl::Cylinderd(0.01, 0.02), T));
    for (int i = 0; i < 100; ++i) {
      Eigen::Vector3d dir;
      for (int k = 0; k < 3; ++k) dir(k) = rng.Normal();
      dir.normalize();
      // A point near the capsule, inside or out by its distance to the segment (points within 0.1 % of the
      // radius of the surface are not judged).
      Eigen::Vector3d q;
      q << rng.Uniform(-1.5, 1.5) * radius, rng.Uniform(-1.5, 1.5) * radius,
          rng.Uniform(-0.5, 0.5) * length + rng.Uniform(-1.5, 1.5) * radius;
      const double off_axis =
          (q - Eigen::Vector3d(0.0, 0.0, std::clamp(q.z(), -0.5 * length, 0.5 * length))).norm();
      if (std::abs(off_axis - radius) > 1e-3 * radius) {
        EXPECT_EQ(cb->rss.contain(T * q), off_axis < radius) << q.transpose();
        if (off_axis < radius) {
          EXPECT_TRUE(cb->obb.contain(T * q)) << q.transpose();
        }
      }
      EXPECT_TRUE(sb->rss.contain(T * (0.999 * sphere.radius * dir)));
      EXPECT_FALSE(sb->rss.contain(T * (1.001 * sphere.radius * dir)));
      Eigen::Vector3d u;
      for (int k = 0; k < 3; ++k) u(k) = rng.Uniform(-0.4995, 0.4995);
      const Eigen::Vector3d inside = u.cwiseProduct(box.side);
      EXPECT_TRUE(bb->rss.contain(T * inside)) << inside.transpose();
      EXPECT_TRUE(bb->obb.contain(T * inside)) << inside.transpose();
      int thin = 0;
      box.side.minCoeff(&thin);
      Eigen::Vector3d beyond = inside;
      beyond(thin) = (rng.Uniform() < 0.5 ? -0.5005 : 0.5005) * box.side(thin);
      EXPECT_FALSE(bb->rss.contain(T * beyond)) << beyond.transpose();
    }
  }
}

TEST(CollisionMesh, ShapeDistancesWithTheClosedFormBoundsAreFclsOwn) {
  // The traversal set up by hand (closed-form bounds) against independent answers, for shapes apart from
  // the mesh: FCL's own distance query between collision objects (its fitted bounds, its GJK leaf tests) for
  // the sphere and the box, whose leaves are GJK's here too; for the capsule, whose leaf is the closed-form
  // segment–triangle distance (GJK's answer differs from it by up to 3e-5 m here), every triangle by brute
  // force.
  const TriangleMesh can = testing::Can();
  const CollisionMesh object(can);
  const auto bvh = object.impl().bvh;
  const fcl::CollisionObjectd target(bvh, fcl::Transform3d::Identity());
  Rng rng(12);
  int compared = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const fcl::Transform3d T = RandomPose(rng);
    const auto compare = [&](const auto& shape) {
      using Shape = std::decay_t<decltype(shape)>;
      const fcl::DistanceResultd ours = detail::MeshShapeDistance(object.impl(), shape, T, 0.0);
      if (ours.min_distance <= 1e-4) return;  // penetration depths are not compared
      if constexpr (std::is_same_v<Shape, fcl::Capsuled>) {
        const Eigen::Vector3d half = T.linear().col(2) * (0.5 * shape.lz);
        double nearest = std::numeric_limits<double>::infinity();
        for (Eigen::Index f = 0; f < can.num_faces(); ++f) {
          const auto corner = [&](int k) -> Eigen::Vector3d {
            return can.vertices.col(can.faces(k, f)).template cast<double>();
          };
          nearest =
              std::min(nearest, ClosestPointsSegmentTriangle(T.translation() - half, T.translation() + half,
                                                             corner(0), corner(1), corner(2))
                                    .distance);
        }
        EXPECT_NEAR(ours.min_distance, nearest - shape.radius, 1e-12);
        ++compared;
        return;
      }
      fcl::DistanceRequestd request(true);
      request.gjk_solver_type = fcl::GST_INDEP;
      fcl::DistanceResultd theirs;
      const fcl::CollisionObjectd o(std::make_shared<Shape>(shape), T);
      fcl::distance(&target, &o, request, theirs);
      EXPECT_NEAR(ours.min_distance, theirs.min_distance, 1e-6);
      ++compared;
    };
    const double radius = rng.Uniform(0.005, 0.02), length = rng.Uniform(0.0, 0.06);
    compare(fcl::Capsuled(radius, length));
    compare(fcl::Sphered(rng.Uniform(0.001, 0.03)));
    Eigen::Vector3d side;
    for (int k = 0; k < 3; ++k) side(k) = rng.Uniform(0.01, 0.05);
    compare(fcl::Boxd(side));
  }
  EXPECT_GT(compared, 300);
}

}  // namespace
}  // namespace vhgrasp::meshing
