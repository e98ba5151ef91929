// Tests of src/meshing/decimate.cpp (moved from the planning tests).
#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>
#include <vector>

#include "test_meshes.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/meshing/decimate.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"

namespace vhgrasp::meshing {
namespace {

using testing::ExpectThrowWith;

TEST(Decimate, KeepsTheBudgetTheVolumeAndAClosedSurface) {
  const TriangleMesh fine = testing::MeshOf(
      testing::UprightCylinder(0.035, 0.14),
      Eigen::AlignedBox3d(Eigen::Vector3d(-0.06, -0.06, -0.03), Eigen::Vector3d(0.06, 0.06, 0.17)),
      testing::SeedAt(0.035, 0, 0.07), 0.004);
  ASSERT_GT(fine.num_faces(), 10000);
  const TriangleMesh coarse = Decimate(fine, 1500);
  EXPECT_LE(coarse.num_faces(), 1500);
  EXPECT_GT(coarse.num_faces(), 1400);
  EXPECT_TRUE(IsWatertight(coarse));
  const double exact = std::numbers::pi * 0.035 * 0.035 * 0.14;
  EXPECT_NEAR(SignedVolume(coarse), exact, 0.03 * exact);
  EXPECT_NEAR(SignedVolume(fine), exact, 0.01 * exact);
  ExpectThrowWith<InvalidArgument>([&] { Decimate(fine, 3); }, {"max_faces = 3; must be >= 4"});
}

}  // namespace
}  // namespace vhgrasp::meshing
