// Tests of src/meshing/decimate.cpp (moved from the planning tests).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "test_meshes.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/meshing/decimate.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
#include "vhgrasp/sim/object_library.hpp"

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

TEST(ClosedCopy, ClosesAHoleAndANonManifoldEdgeSoThatDecimationTakesIt) {
  const TriangleMesh fine = testing::MeshOf(
      testing::UprightCylinder(0.035, 0.14),
      Eigen::AlignedBox3d(Eigen::Vector3d(-0.06, -0.06, -0.03), Eigen::Vector3d(0.06, 0.06, 0.17)),
      testing::SeedAt(0.035, 0, 0.07), 0.004);
  const double volume = SignedVolume(fine);
  EXPECT_EQ(ClosedCopy(fine).faces, fine.faces);  // a closed mesh: the same faces
  // One face dropped (a hole of three edges) and another face's copy added with a fourth vertex (its edge
  // then has three faces: non-manifold), as welding a scan's seams can leave it.
  TriangleMesh broken = fine;
  broken.faces.col(0) = broken.faces.col(broken.num_faces() - 1);
  broken.faces.conservativeResize(3, broken.num_faces() - 1);
  const Eigen::Index v = broken.num_vertices();
  broken.vertices.conservativeResize(3, v + 1);
  broken.vertices.col(v) = broken.vertices.col(broken.faces(0, 10)) + Eigen::Vector3f(0.0F, 0.0F, 0.002F);
  broken.faces.conservativeResize(3, broken.num_faces() + 1);
  broken.faces.col(broken.num_faces() - 1) =
      Eigen::Vector3i(broken.faces(1, 10), broken.faces(0, 10), static_cast<int>(v));
  const EdgeReport defects = AnalyzeEdges(broken);
  ASSERT_GT(defects.boundary_edges, 0);
  ASSERT_GT(defects.nonmanifold_edges, 0);
  ExpectThrowWith<InvalidArgument>([&] { Decimate(broken, 1500); }, {"not closed"});
  const TriangleMesh closed = ClosedCopy(broken);
  EXPECT_TRUE(IsWatertight(closed));
  EXPECT_NEAR(SignedVolume(closed), volume, 1e-3 * volume);  // outward, and nothing but the hole changed
  EXPECT_NEAR(static_cast<double>(closed.num_faces()), static_cast<double>(fine.num_faces()), 4.0);
  EXPECT_LE(Decimate(closed, 1500).num_faces(), 1500);
}

TEST(ClosedCopy, ClosesTheRealScansTheObjectLibraryLeavesOpen) {
  const auto shared = testing::SharedData();
  if (shared.empty() || !std::filesystem::exists(shared / "objects" / "025_mug.obj")) {
    GTEST_SKIP() << "no ../shared/data/objects";
  }
  // Welded, the mug, the sponge and the tuna can keep a few open and non-manifold edges; the can is closed.
  for (const auto& [name, closed_as_loaded] : {std::pair<const char*, bool>{"025_mug", false},
                                               {"026_sponge", false},
                                               {"007_tuna_fish_can", false},
                                               {"002_master_chef_can", true}}) {
    const sim::SimObject object =
        sim::ObjectLibrary().Load(shared / "objects" / (std::string(name) + ".obj"));
    EXPECT_EQ(object.watertight, closed_as_loaded) << name;
    const TriangleMesh closed = ClosedCopy(object.mesh);
    EXPECT_TRUE(IsWatertight(closed)) << name;
    EXPECT_NEAR(SignedVolume(closed), object.volume_m3, 0.01 * object.volume_m3) << name;
    EXPECT_LE(Decimate(closed, 3000).num_faces(), 3000) << name;
  }
}

}  // namespace
}  // namespace vhgrasp::meshing
