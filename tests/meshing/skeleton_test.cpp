// Tests of src/meshing/skeleton.cpp (moved from the planning tests).
#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>
#include <vector>

#include "test_meshes.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
#include "vhgrasp/meshing/skeleton.hpp"

namespace vhgrasp::meshing {
namespace {

using testing::ExpectThrowWith;

TEST(Skeleton, OfACylinderRunsAlongItsAxis) {
  const TriangleMesh mesh = testing::Can();
  const Skeleton s = Skeletonizer().Run(mesh);
  ASSERT_GT(s.vertices.cols(), 5);
  double zmin = 1.0;
  double zmax = -1.0;
  for (Eigen::Index i = 0; i < s.vertices.cols(); ++i) {
    EXPECT_LT(s.vertices.col(i).head<2>().norm(), 0.005)
        << "vertex " << i << ": " << s.vertices.col(i).transpose();
    zmin = std::min(zmin, s.vertices(2, i));
    zmax = std::max(zmax, s.vertices(2, i));
  }
  EXPECT_GT(zmax - zmin, 0.06);  // a 14 cm can: the skeleton spans its middle
  // At most a short spur at a cap: no more than one branch.
  const std::vector<int> degree = s.Degrees();
  EXPECT_LE(std::count_if(degree.begin(), degree.end(), [](int d) { return d > 2; }), 1);
  // Every surface point maps to exactly one skeleton vertex.
  std::size_t mapped = 0;
  for (const auto& m : s.mapped) mapped += m.size();
  EXPECT_EQ(mapped, static_cast<std::size_t>(s.surface_points.cols()));
}

TEST(Skeleton, IsTheSameOnEveryRun) {
  // CGAL's flow orders its work by heap addresses unless its allocations are made deterministic.
  const TriangleMesh mesh = testing::Mug();
  const Skeleton a = Skeletonizer().Run(mesh);
  std::vector<std::vector<char>> noise;  // shift the heap between the runs
  for (int i = 0; i < 2000; ++i) noise.emplace_back(static_cast<std::size_t>(1 + 37 * i % 401));
  const Skeleton b = Skeletonizer().Run(mesh);
  ASSERT_EQ(a.vertices.cols(), b.vertices.cols());
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.edges, b.edges);
}

TEST(Skeleton, RejectsAnOpenMeshAndSeveralComponentsClearly) {
  TriangleMesh open = testing::BoxMesh({0.05, 0.05, 0.05});
  open.faces.conservativeResize(3, 11);
  ExpectThrowWith<InvalidArgument>([&] { Skeletonizer().Run(open); }, {"not closed (11 faces, 3 boundary"});
  const TriangleMesh two = testing::TwoBoxes();
  ExpectThrowWith<InvalidArgument>([&] { Skeletonizer().Run(two); }, {"2 components; it needs exactly one"});
}

}  // namespace
}  // namespace vhgrasp::meshing
