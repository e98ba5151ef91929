#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "test_meshes.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/gpis/gpis.hpp"
#include "vhgrasp/meshing/marching_cubes.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"

namespace vhgrasp::meshing {
namespace {
using testing::ExpectThrowWith;

TEST(MeshUtils, UnitCubeIsClosedWithAreaSixAndVolumeOne) {
  const TriangleMesh cube = testing::BoxMesh(Eigen::Vector3d::Ones(), Eigen::Vector3d::Constant(0.5));
  EXPECT_TRUE(IsWatertight(cube));
  EXPECT_EQ(EulerCharacteristic(cube), 2);
  EXPECT_NEAR(Area(cube), 6.0, 1e-12);
  EXPECT_NEAR(SignedVolume(cube), 1.0, 1e-12);
  std::vector<int> labels;
  EXPECT_EQ(ConnectedComponents(cube, labels), 1);
}

TEST(MeshUtils, WindingNumberIsOneInsideAndZeroOutside) {
  const TriangleMesh box = testing::BoxMesh(Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_NEAR(WindingNumber(box, Eigen::Vector3d(0.01, 0.02, -0.1)), 1.0, 1e-9);
  EXPECT_NEAR(WindingNumber(box, Eigen::Vector3d(0.2, 0, 0)), 0.0, 1e-9);
  EXPECT_NEAR(WindingNumber(box, Eigen::Vector3d(0.0, 0.5, 3.0)), 0.0, 1e-9);
}

TEST(MeshUtils, AreaCentroidOfASheetIsItsMiddle) {
  TriangleMesh sheet;  // a 0.2 × 0.1 m rectangle in z = 0 around (0.3, 0, 0): two triangles
  sheet.vertices.resize(3, 4);
  sheet.vertices << 0.2F, 0.4F, 0.4F, 0.2F, -0.05F, -0.05F, 0.05F, 0.05F, 0, 0, 0, 0;
  sheet.faces.resize(3, 2);
  sheet.faces << 0, 0, 1, 2, 2, 3;
  EXPECT_TRUE(AreaCentroid(sheet).isApprox(Eigen::Vector3d(0.3, 0, 0), 1e-6));
  EXPECT_NEAR(Area(sheet), 0.02, 1e-9);
}

TEST(MeshUtils, FlippedOpenAndDoubledMeshesAreDetected) {
  TriangleMesh flipped = testing::BoxMesh(Eigen::Vector3d::Ones(), Eigen::Vector3d::Constant(0.5));
  flipped.faces.row(1).swap(flipped.faces.row(2));
  EXPECT_NEAR(SignedVolume(flipped), -1.0, 1e-12);
  EXPECT_TRUE(IsWatertight(flipped));  // consistently flipped is still closed and consistent
  TriangleMesh one_flipped = testing::BoxMesh(Eigen::Vector3d::Ones(), Eigen::Vector3d::Constant(0.5));
  std::swap(one_flipped.faces(1, 0), one_flipped.faces(2, 0));
  EXPECT_FALSE(IsWatertight(one_flipped));
  EXPECT_EQ(AnalyzeEdges(one_flipped).misoriented_edges, 3);
  TriangleMesh open = testing::BoxMesh(Eigen::Vector3d::Ones(), Eigen::Vector3d::Constant(0.5));
  open.faces.conservativeResize(3, 11);
  EXPECT_FALSE(IsWatertight(open));
  EXPECT_EQ(AnalyzeEdges(open).boundary_edges, 3);
  EXPECT_EQ(EulerCharacteristic(open), 1);
  // Two cubes: two components; the largest is kept with its vertices renumbered.
  TriangleMesh two = testing::BoxMesh(Eigen::Vector3d::Ones(), Eigen::Vector3d::Constant(0.5));
  const TriangleMesh b = testing::BoxMesh(Eigen::Vector3d::Ones(), Eigen::Vector3d::Constant(0.5));
  two.vertices.conservativeResize(3, 16);
  two.vertices.rightCols(8) = b.vertices.array() + 5.0F;
  two.faces.conservativeResize(3, 23);
  two.faces.rightCols(11) = b.faces.leftCols(11).array() + 8;
  std::vector<int> labels;
  EXPECT_EQ(ConnectedComponents(two, labels), 2);
  const TriangleMesh largest = LargestComponent(two);
  EXPECT_EQ(largest.num_faces(), 12);
  EXPECT_EQ(largest.num_vertices(), 8);
  EXPECT_NEAR(SignedVolume(largest), 1.0, 1e-12);
}

BatchField Sphere(const Eigen::Vector3d& c, double r) {
  return [=](const Eigen::Matrix3Xd& p, Eigen::VectorXd& v) {
    v = (r - (p.colwise() - c).colwise().norm().array()).matrix().transpose();
  };
}

BatchField Box(const Eigen::Vector3d& c, const Eigen::Vector3d& half) {
  return [=](const Eigen::Matrix3Xd& p, Eigen::VectorXd& v) {
    v.resize(p.cols());
    for (Eigen::Index i = 0; i < p.cols(); ++i)
      v(i) = (half.array() - (p.col(i) - c).array().abs()).minCoeff();
  };
}

MarchingCubes::Options At(double resolution, bool track) {
  MarchingCubes::Options o;
  o.resolution_m = resolution;
  o.track_surface = track;
  return o;
}

TEST(MarchingCubes, SphereAt2mmIsClosedWithAnalyticAreaAndVolume) {
  const Eigen::Vector3d c(0.0013, -0.0007, 0.0021);  // off the grid's symmetry
  const double r = 0.05;
  const Eigen::AlignedBox3d box(c - Eigen::Vector3d::Constant(0.06), c + Eigen::Vector3d::Constant(0.06));
  Eigen::Matrix3Xd seed(3, 1);
  seed.col(0) = c + Eigen::Vector3d(r, 0, 0);
  const MeshingResult m = MarchingCubes(At(0.002, true)).Run(Sphere(c, r), box, seed);
  EXPECT_TRUE(IsWatertight(m.mesh));
  EXPECT_EQ(EulerCharacteristic(m.mesh), 2);
  EXPECT_EQ(m.components, 1);
  EXPECT_NEAR(Area(m.mesh), 4 * std::numbers::pi * r * r, 0.01 * 4 * std::numbers::pi * r * r);
  const double volume = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_GT(SignedVolume(m.mesh), 0.0);
  EXPECT_NEAR(SignedVolume(m.mesh), volume, 0.01 * volume);
  // Every vertex lies on the sphere to within the interpolation error of a 2 mm grid.
  const Eigen::ArrayXf d = (m.mesh.vertices.colwise() - c.cast<float>()).colwise().norm().array() - 0.05F;
  EXPECT_LT(d.abs().maxCoeff(), 1e-4F);
}

TEST(MarchingCubes, BoxAt2mmIsClosedWithAnalyticAreaAndVolume) {
  const Eigen::Vector3d c(0.0011, 0.0003, -0.0009);
  const Eigen::Vector3d half(0.03, 0.04, 0.06);
  const Eigen::AlignedBox3d box(c - half - Eigen::Vector3d::Constant(0.01),
                                c + half + Eigen::Vector3d::Constant(0.01));
  Eigen::Matrix3Xd seed(3, 1);
  seed.col(0) = c + Eigen::Vector3d(half.x(), 0, 0);
  const MeshingResult m = MarchingCubes(At(0.002, true)).Run(Box(c, half), box, seed);
  EXPECT_TRUE(IsWatertight(m.mesh));
  EXPECT_EQ(EulerCharacteristic(m.mesh), 2);
  const Eigen::Vector3d s = 2 * half;
  const double area = 2 * (s.x() * s.y() + s.y() * s.z() + s.z() * s.x());
  EXPECT_NEAR(Area(m.mesh), area, 0.01 * area);
  EXPECT_NEAR(SignedVolume(m.mesh), s.prod(), 0.01 * s.prod());
}

TEST(MarchingCubes, TrackedAndFullGridPathsGiveTheSameMesh) {
  const Eigen::Vector3d c(0.001, 0.002, 0.003);
  const Eigen::AlignedBox3d box(c - Eigen::Vector3d::Constant(0.07), c + Eigen::Vector3d::Constant(0.07));
  Eigen::Matrix3Xd seed(3, 1);
  seed.col(0) = c + Eigen::Vector3d(0, 0, 0.05);
  const MeshingResult tracked = MarchingCubes(At(0.004, true)).Run(Sphere(c, 0.05), box, seed);
  const MeshingResult full = MarchingCubes(At(0.004, false)).Run(Sphere(c, 0.05), box, seed);
  EXPECT_EQ(tracked.mesh.vertices, full.mesh.vertices);
  EXPECT_EQ(tracked.mesh.faces, full.mesh.faces);
  EXPECT_LT(tracked.evaluations, full.evaluations / 3);
}

TEST(MarchingCubes, RandomFieldsNeverLeaveBoundaryEdges) {
  // A sum of random bumps, windowed so the border is outside: full of ambiguous cube configurations.
  Rng rng(21);
  int meshed = 0;
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::Matrix3Xd centres(3, 12);
    Eigen::VectorXd weights(12);
    for (int k = 0; k < 12; ++k) {
      centres.col(k) =
          Eigen::Vector3d(rng.Uniform(-0.8, 0.8), rng.Uniform(-0.8, 0.8), rng.Uniform(-0.8, 0.8));
      weights(k) = rng.Uniform(-1.0, 1.5);
    }
    const BatchField field = [&](const Eigen::Matrix3Xd& p, Eigen::VectorXd& v) {
      v.resize(p.cols());
      for (Eigen::Index i = 0; i < p.cols(); ++i) {
        double f = -0.3;
        for (int k = 0; k < 12; ++k)
          f += weights(k) * std::exp(-(p.col(i) - centres.col(k)).squaredNorm() / 0.08);
        v(i) = f - 30.0 * std::max(0.0, p.col(i).cwiseAbs().maxCoeff() - 0.8);  // negative near the border
      }
    };
    MarchingCubes::Options o = At(0.07, false);
    o.keep_largest_component = false;
    const Eigen::AlignedBox3d box(Eigen::Vector3d::Constant(-1.0), Eigen::Vector3d::Constant(1.0));
    const MeshingResult m = MarchingCubes(o).Run(field, box, Eigen::Matrix3Xd(3, 0));
    if (m.mesh.num_faces() == 0) continue;
    ++meshed;
    const EdgeReport e = AnalyzeEdges(m.mesh);
    EXPECT_EQ(e.boundary_edges, 0) << "trial " << trial;
    EXPECT_EQ(e.nonmanifold_edges, 0) << "trial " << trial;
    EXPECT_EQ(e.misoriented_edges, 0) << "trial " << trial;
    EXPECT_GT(SignedVolume(m.mesh), 0.0);
  }
  EXPECT_GE(meshed, 8);
}

TEST(MarchingCubes, SurfaceReachingTheBorderAndHugeGridsAreErrors) {
  // The sphere pokes out of every side of the box.
  const Eigen::AlignedBox3d small(Eigen::Vector3d::Constant(-0.045), Eigen::Vector3d::Constant(0.045));
  Eigen::Matrix3Xd seed = Eigen::Matrix3Xd::Zero(3, 1);
  ExpectThrowWith<Error>(
      [&] { MarchingCubes(At(0.005, false)).Run(Sphere(Eigen::Vector3d::Zero(), 0.05), small, seed); },
      {"reaches the border", "margin_m"});
  const Eigen::AlignedBox3d big(Eigen::Vector3d::Constant(-10), Eigen::Vector3d::Constant(10));
  ExpectThrowWith<Error>(
      [&] { MarchingCubes(At(0.001, true)).Run(Sphere(Eigen::Vector3d::Zero(), 0.05), big, seed); },
      {"exceeds max_grid_vertices", "coarser resolution_m"});
  ExpectThrowWith<InvalidArgument>([] { MarchingCubes(At(0.0, true)); },
                                   {"resolution_m = 0", "must be in [0.0005, 0.1] m"});
}

TEST(MarchingCubes, GpisOfAHalfSeenSphereGivesOneClosedSurfaceWithVariance) {
  Rng rng(5);
  PointCloud cloud;
  cloud.points.resize(3, 100);
  cloud.normals.resize(3, 100);
  for (int i = 0; i < 100; ++i) {
    Eigen::Vector3d u = rng.UnitVector();
    if (u.x() > 0) u.x() = -u.x();
    cloud.points.col(i) = (0.05 * u).cast<float>();
    cloud.normals.col(i) = u.cast<float>();
  }
  const gpis::Model model = gpis::Gpis().Fit(cloud);
  const MeshingResult tracked = MarchingCubes().Run(model);
  EXPECT_TRUE(IsWatertight(tracked.mesh));
  EXPECT_EQ(tracked.components, 1);
  EXPECT_EQ(EulerCharacteristic(tracked.mesh), 2);
  const double volume = 4.0 / 3.0 * std::numbers::pi * std::pow(0.05, 3);
  EXPECT_NEAR(SignedVolume(tracked.mesh), volume, 0.1 * volume);
  ASSERT_EQ(tracked.mesh.vertex_scalar.size(), tracked.mesh.num_vertices());
  EXPECT_GE(tracked.mesh.vertex_scalar.minCoeff(), 0.0F);
  // The unseen back (x > 0) is more uncertain than the seen front.
  double front = 0.0, back = 0.0;
  int nf = 0, nb = 0;
  for (Eigen::Index v = 0; v < tracked.mesh.num_vertices(); ++v) {
    (tracked.mesh.vertices(0, v) < -0.02F ? front : back) += tracked.mesh.vertex_scalar(v);
    (tracked.mesh.vertices(0, v) < -0.02F ? nf : nb)++;
  }
  EXPECT_GT(back / nb, front / nf);
  // The full grid (the oracle) gives the same mesh; without the variance, no vertex_scalar.
  MarchingCubes::Options o;
  o.track_surface = false;
  o.vertex_variance = false;
  const MeshingResult full = MarchingCubes(o).Run(model);
  EXPECT_EQ(full.mesh.faces, tracked.mesh.faces);
  EXPECT_EQ(full.mesh.vertices, tracked.mesh.vertices);
  EXPECT_FALSE(full.mesh.has_scalar());
  EXPECT_TRUE(tracked.timings.Has("variance"));
  EXPECT_FALSE(full.timings.Has("variance"));
}

}  // namespace
}  // namespace vhgrasp::meshing

namespace vhgrasp::meshing {
namespace {

TEST(MeshUtils, VolumeCentroidOfAnOffsetBoxIsItsCentre) {
  const Eigen::Vector3d c(0.3, -0.2, 0.1);
  EXPECT_TRUE(VolumeCentroid(testing::BoxMesh(Eigen::Vector3d(0.02, 0.05, 0.1), c)).isApprox(c, 1e-6));
  TriangleMesh flat;
  flat.vertices = Eigen::Matrix3Xf::Random(3, 3);
  flat.faces = Eigen::Matrix3Xi(3, 2);  // a triangle and its back: closed, no volume
  flat.faces << 0, 0, 1, 2, 2, 1;
  EXPECT_THROW(VolumeCentroid(flat), InvalidArgument);
}

}  // namespace
}  // namespace vhgrasp::meshing
