// sim::ObjectLibrary (loading, unit check, repair) and sim::ObjectGenerator.

#include <gtest/gtest.h>

#include <cmath>

#include "test_meshes.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/io/mesh_io.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
#include "vhgrasp/sim/object_generator.hpp"
#include "vhgrasp/sim/object_library.hpp"

namespace vhgrasp::sim {
namespace {

using testing::BoxMesh;
using testing::ExpectThrowWith;
using testing::TempDir;

/// The box with every face given its own three vertices (as a textured OBJ splits them along UV seams) and
/// every other face turned inside out.
TriangleMesh SplitAndScrambled(const TriangleMesh& box) {
  TriangleMesh m;
  m.vertices.resize(3, 3 * box.num_faces());
  m.faces.resize(3, box.num_faces());
  for (Eigen::Index f = 0; f < box.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) m.vertices.col(3 * f + k) = box.vertices.col(box.faces(k, f));
    m.faces.col(f) = Eigen::Vector3i(3 * f, 3 * f + 1, 3 * f + 2);
    if (f % 2 == 1) std::swap(m.faces(1, f), m.faces(2, f));
  }
  return m;
}

TEST(ObjectLibrary, RepairWeldsSplitVerticesAndOrientsEveryFaceOutward) {
  const TriangleMesh box = BoxMesh(Eigen::Vector3d(0.05, 0.08, 0.12));
  const TriangleMesh scrambled = SplitAndScrambled(box);
  ASSERT_FALSE(meshing::IsWatertight(scrambled));
  const SimObject o = ObjectLibrary().Prepare(scrambled, "box");
  EXPECT_EQ(o.mesh.num_vertices(), 8);
  EXPECT_EQ(o.repair.merged_vertices, 36 - 8);
  EXPECT_EQ(o.repair.flipped_faces, 6);
  EXPECT_EQ(o.repair.components, 1);
  EXPECT_TRUE(o.watertight);
  EXPECT_NEAR(o.volume_m3, 0.05 * 0.08 * 0.12, 1e-9);
  EXPECT_TRUE(o.centroid_m.isZero(1e-6));
  EXPECT_TRUE(o.extent_m.isApprox(Eigen::Vector3d(0.05, 0.08, 0.12), 1e-5));
}

TEST(ObjectLibrary, RepairTurnsAnInsideOutMeshAroundAndDropsDegenerateAndDuplicateFaces) {
  TriangleMesh box = BoxMesh(Eigen::Vector3d(0.1, 0.1, 0.1));
  box.faces.row(1).swap(box.faces.row(2));  // every face inward
  Eigen::Matrix3Xi faces(3, box.num_faces() + 2);
  faces << box.faces, Eigen::Vector3i(0, 0, 1), box.faces.col(0);
  box.faces = faces;
  const SimObject o = ObjectLibrary().Prepare(box, "inside_out");
  EXPECT_EQ(o.repair.degenerate_faces, 1);
  EXPECT_EQ(o.repair.duplicate_faces, 1);
  EXPECT_EQ(o.repair.flipped_faces, 12);
  EXPECT_TRUE(o.watertight);
  EXPECT_NEAR(o.volume_m3, 1e-3, 1e-9);
}

TEST(ObjectLibrary, KeepsAMeshWithAHoleAndSaysSo) {
  TriangleMesh box = BoxMesh(Eigen::Vector3d(0.1, 0.1, 0.1));
  box.faces.conservativeResize(3, 11);  // one triangle missing
  const SimObject o = ObjectLibrary().Prepare(box, "holed");
  EXPECT_FALSE(o.watertight);
  EXPECT_EQ(o.edges.boundary_edges, 3);
  ASSERT_FALSE(o.notes.empty());
  EXPECT_NE(o.notes[0].find("3 boundary edges"), std::string::npos);
}

TEST(ObjectLibrary, RefusesImplausibleUnitsNamingTheFactor) {
  const TriangleMesh mm = BoxMesh(Eigen::Vector3d(50, 80, 120));  // a box in millimetres
  ExpectThrowWith<InvalidArgument>([&] { ObjectLibrary().Prepare(mm, "box_mm"); },
                                   {"box_mm", "largest side is 120", "millimetres", "--scale 0.001"});
  ObjectLibrary::Options o;
  o.scale = 0.001;
  const SimObject scaled = ObjectLibrary(o).Prepare(mm, "box_mm");
  EXPECT_NEAR(scaled.extent_m.z(), 0.12, 1e-6);
  EXPECT_NEAR(scaled.scale, 0.001, 0.0);
  const TriangleMesh tiny = BoxMesh(Eigen::Vector3d(0.001, 0.002, 0.003));
  ExpectThrowWith<InvalidArgument>([&] { ObjectLibrary().Prepare(tiny, "speck"); }, {"speck", "0.01 to 1 m"});
}

TEST(ObjectLibrary, BadMeshesGiveErrorsNamingTheFileAndTheProblem) {
  TempDir dir;
  ExpectThrowWith<IoError>([&] { ObjectLibrary().Load(dir / "missing.obj"); }, {"missing.obj"});
  testing::WriteText(dir / "points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  ExpectThrowWith<FormatError>([&] { ObjectLibrary().Load(dir / "points.obj"); }, {"points.obj"});
  testing::WriteText(dir / "garbage.stl", "this is not a mesh\n");
  ExpectThrowWith<FormatError>([&] { ObjectLibrary().Load(dir / "garbage.stl"); }, {"garbage.stl"});
  TriangleMesh nan = BoxMesh(Eigen::Vector3d(0.1, 0.1, 0.1));
  nan.vertices(1, 5) = std::nanf("");
  ExpectThrowWith<InvalidArgument>([&] { ObjectLibrary().Prepare(nan, "nan_box"); },
                                   {"nan_box", "vertex 5 is not finite"});
  TriangleMesh empty;
  empty.vertices = nan.vertices;
  empty.faces.resize(3, 0);
  ExpectThrowWith<InvalidArgument>([&] { ObjectLibrary().Prepare(empty, "empty"); }, {"empty", "no faces"});
  // The file route wraps the same checks as FormatError naming the file.
  TriangleMesh big = BoxMesh(Eigen::Vector3d(50, 80, 120));
  io::WriteMeshPly(dir / "big.ply", big);
  ExpectThrowWith<FormatError>([&] { ObjectLibrary().Load(dir / "big.ply"); }, {"big.ply", "millimetres"});
  ExpectThrowWith<IoError>([&] { ObjectLibrary().LoadDirectory(dir / "nope"); }, {"nope"});
}

TEST(ObjectLibrary, LoadsRealScansWhenPresent) {
  const auto shared = testing::SharedData();
  if (shared.empty() || !std::filesystem::exists(shared / "objects" / "025_mug.obj")) {
    GTEST_SKIP() << "no ../shared/data/objects";
  }
  // The importer splits the YCB files' vertices along UV seams; welding them closes the can again.
  const SimObject can = ObjectLibrary().Load(shared / "objects" / "002_master_chef_can.obj");
  EXPECT_TRUE(can.watertight) << can.Report();
  EXPECT_GT(can.repair.merged_vertices, 0);
  EXPECT_EQ(can.mesh.num_faces(), 16384);
  EXPECT_NEAR(can.extent_m.z(), 0.14, 0.01);
  // The mug file holds 3 pairs of distinct vertices at identical positions: welded, they leave a few
  // open and non-manifold edges, reported, and the mesh is still usable.
  const SimObject mug = ObjectLibrary().Load(shared / "objects" / "025_mug.obj");
  EXPECT_FALSE(mug.watertight);
  EXPECT_LT(mug.edges.boundary_edges + mug.edges.nonmanifold_edges, 20) << mug.Report();
  EXPECT_NE(mug.Report().find("non-manifold"), std::string::npos);
  EXPECT_GT(mug.volume_m3, 1e-4);
  EXPECT_LT(mug.extent_m.maxCoeff(), 0.2);
}

TEST(ObjectGenerator, EveryKindIsWatertightAndInTheGraspableRange) {
  const ObjectGenerator generator;
  for (ObjectKind kind : AllObjectKinds()) {
    for (int index = 0; index < 1; ++index) {
      const GeneratedObject g = generator.Generate(7, index, kind);
      SCOPED_TRACE(g.name);
      EXPECT_EQ(g.kind, kind);
      EXPECT_TRUE(meshing::IsWatertight(g.mesh));
      std::vector<int> labels;
      EXPECT_EQ(meshing::ConnectedComponents(g.mesh, labels), 1);
      EXPECT_LE(g.mesh.num_faces(), generator.options().max_faces);
      const Eigen::Vector3f extent =
          g.mesh.vertices.rowwise().maxCoeff() - g.mesh.vertices.rowwise().minCoeff();
      EXPECT_GE(extent.maxCoeff(), 0.02f);
      EXPECT_LE(extent.maxCoeff(), 0.25f);
      EXPECT_GT(meshing::SignedVolume(g.mesh), 0.0);
      EXPECT_NEAR(g.mesh.vertices.row(2).minCoeff(), 0.0f, 0.004f);  // standing on z = 0
    }
  }
}

TEST(ObjectGenerator, PrimitivesHaveTheirAnalyticVolumes) {
  const ObjectGenerator generator;
  const auto dim = [](const GeneratedObject& g, const std::string& name) {
    for (const auto& [n, v] : g.dimensions_m) {
      if (n == name) return v;
    }
    ADD_FAILURE() << "no dimension " << name;
    return 0.0;
  };
  const GeneratedObject sphere = generator.Generate(3, 0, ObjectKind::kSphere);
  const double r = dim(sphere, "radius");
  EXPECT_NEAR(meshing::SignedVolume(sphere.mesh), 4.0 / 3.0 * M_PI * r * r * r, 0.02 * std::pow(r, 3) * 4.19);
  const GeneratedObject cylinder = generator.Generate(3, 1, ObjectKind::kCylinder);
  const double cv = M_PI * std::pow(dim(cylinder, "radius"), 2) * dim(cylinder, "height");
  EXPECT_NEAR(meshing::SignedVolume(cylinder.mesh), cv, 0.02 * cv);
  const GeneratedObject box = generator.Generate(3, 2, ObjectKind::kBox);
  const double bv = dim(box, "size_x") * dim(box, "size_y") * dim(box, "size_z");
  EXPECT_NEAR(meshing::SignedVolume(box.mesh), bv, 0.03 * bv);  // rounded edges take a little off
}

TEST(ObjectGenerator, ObjectIOfSeedSIsTheSameWhateverElseIsMade) {
  const ThreadPool pool(2);
  const auto a = ObjectGenerator().GenerateMany(0, 4, 11);
  const auto b = ObjectGenerator().GenerateMany(2, 2, 11, &pool);
  ASSERT_EQ(a.size(), 4u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(a[2 + i].name, b[i].name);
    EXPECT_EQ(a[2 + i].mesh.vertices, b[i].mesh.vertices);
    EXPECT_EQ(a[2 + i].mesh.faces, b[i].mesh.faces);
  }
  EXPECT_NE(a[0].dimensions_m, a[1].dimensions_m);
  EXPECT_NE(ObjectGenerator().Generate(12, 0).dimensions_m, ObjectGenerator().Generate(11, 0).dimensions_m);
}

TEST(ObjectGenerator, KindsParseAndBadOptionsAreRefused) {
  for (ObjectKind k : AllObjectKinds()) EXPECT_EQ(ParseObjectKind(ToString(k)), k);
  ExpectThrowWith<InvalidArgument>([] { ParseObjectKind("teapot"); }, {"teapot", "spray_bottle"});
  ObjectGenerator::Options o;
  o.max_faces = 10;
  ExpectThrowWith<InvalidArgument>([&] { ObjectGenerator{o}; }, {"max_faces = 10"});
  ObjectGenerator::Options only;
  only.kinds = {ObjectKind::kMug};
  EXPECT_EQ(ObjectGenerator(only).Generate(5, 9).kind, ObjectKind::kMug);
}

}  // namespace
}  // namespace vhgrasp::sim
