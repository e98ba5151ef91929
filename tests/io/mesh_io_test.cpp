#include "vhgrasp/io/mesh_io.hpp"

#include <gtest/gtest.h>

#include <cstring>

#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::io {
namespace {
using testing::ExpectThrowWith;
using testing::ReadText;
using testing::TempDir;
using testing::WriteText;

const char* kCubeObj =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
    "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";

TriangleMesh Tetrahedron() {
  TriangleMesh m;
  m.vertices.resize(3, 4);
  m.vertices << 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1;
  m.faces.resize(3, 4);
  m.faces << 0, 0, 0, 1, 2, 1, 3, 2, 1, 3, 2, 3;
  m.vertex_scalar.resize(4);
  m.vertex_scalar << 0.5F, 1.5F, 2.5F, 3.5F;
  return m;
}

TEST(MeshIo, ObjQuadsAreTriangulatedAndSharedVerticesJoined) {
  TempDir dir;
  WriteText(dir / "cube.obj", kCubeObj);
  const TriangleMesh m = ReadMesh(dir / "cube.obj");
  EXPECT_EQ(m.num_faces(), 12);
  EXPECT_EQ(m.num_vertices(), 8);
  EXPECT_TRUE(m.vertices.rowwise().minCoeff().isZero());
  EXPECT_TRUE(m.vertices.rowwise().maxCoeff().isOnes());
}

TEST(MeshIo, AsciiStlIsRead) {
  TempDir dir;
  WriteText(
      dir / "t.stl",
      "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
      "endsolid t\n");
  const TriangleMesh m = ReadMesh(dir / "t.stl");
  EXPECT_EQ(m.num_faces(), 1);
  EXPECT_EQ(m.num_vertices(), 3);
}

TEST(MeshIo, ColladaAndGltfTextAreRead) {
  TempDir dir;
  WriteText(dir / "t.dae", R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries><geometry id="g"><mesh>
    <source id="p"><float_array id="pa" count="9">0 0 0 1 0 0 0 1 0</float_array>
      <technique_common><accessor source="#pa" count="3" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g"/></node></visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)");
  const TriangleMesh dae = ReadMesh(dir / "t.dae");
  EXPECT_EQ(dae.num_faces(), 1);
  EXPECT_NEAR(dae.vertices.colwise().norm().maxCoeff(), 1.0F, 1e-6F);
  // A glTF 2.0 text file with its buffer inline: one triangle, positions (0,0,0), (2,0,0), (0,2,0).
  WriteText(dir / "t.gltf", R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
 "nodes": [{"mesh": 0}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
 "buffers": [{"byteLength": 36,
   "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAAAAQAAAAAAAAAAAAAAAAAAAAEAAAAAA"}],
 "bufferViews": [{"buffer": 0, "byteLength": 36}],
 "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                "min": [0, 0, 0], "max": [2, 2, 0]}]})");
  const TriangleMesh gltf = ReadMesh(dir / "t.gltf");
  EXPECT_EQ(gltf.num_faces(), 1);
  EXPECT_NEAR(gltf.vertices.colwise().norm().maxCoeff(), 2.0F, 1e-6F);
}

TEST(MeshIo, PlyWithScalarIsReadBackByAssimpAndStoresTheScalar) {
  TempDir dir;
  const TriangleMesh tet = Tetrahedron();
  WriteMeshPly(dir / "t.ply", tet);
  const TriangleMesh back = ReadMesh(dir / "t.ply");
  EXPECT_EQ(back.num_faces(), 4);
  EXPECT_EQ(back.num_vertices(), 4);
  // Check the stored scalar independently of our reader: header property and the binary vertex records.
  const std::string bytes = ReadText(dir / "t.ply");
  const auto end = bytes.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  EXPECT_NE(bytes.find("property float variance\n"), std::string::npos);
  const char* data = bytes.data() + end + std::strlen("end_header\n");
  for (int v = 0; v < 4; ++v) {
    float record[4];
    std::memcpy(record, data + 16 * v, 16);
    EXPECT_EQ(record[3], tet.vertex_scalar(v));
    EXPECT_EQ(record[0], tet.vertices(0, v));
  }
}

TEST(MeshIo, GlbRoundTripsThroughAssimpsGltfImporter) {
  TempDir dir;
  SceneExport scene;
  scene.AddMeshColoredByScalar("estimate", Tetrahedron());
  WriteText(dir / "cube.obj", kCubeObj);
  scene.AddMesh("cube", ReadMesh(dir / "cube.obj"), Eigen::Vector4f(1, 0, 0, 1));
  PointCloud points;
  points.points = Eigen::Matrix3Xf::Random(3, 10);
  scene.AddPoints("cloud", points, Eigen::Vector4f(0, 0, 1, 1));
  scene.WriteGlb(dir / "scene.glb");
  EXPECT_EQ(ReadText(dir / "scene.glb").substr(0, 4), "glTF");
  const TriangleMesh back = ReadMesh(dir / "scene.glb");  // the point set is dropped on import
  EXPECT_EQ(back.num_faces(), 4 + 12);
}

TEST(MeshIo, WriteMeshChoosesTheFormatByExtension) {
  TempDir dir;
  WriteMesh(dir / "m.glb", Tetrahedron());
  EXPECT_EQ(ReadMesh(dir / "m.glb").num_faces(), 4);
  ExpectThrowWith<InvalidArgument>([&] { WriteMesh(dir / "m.xyz", Tetrahedron()); },
                                   {"expected a .ply or .glb"});
}

TEST(MeshIo, BadFilesGiveErrorsNamingTheFile) {
  TempDir dir;
  ExpectThrowWith<IoError>([&] { ReadMesh(dir / "missing.obj"); }, {"missing.obj", "no such file"});
  WriteText(dir / "empty.obj", "");
  ExpectThrowWith<FormatError>([&] { ReadMesh(dir / "empty.obj"); }, {"empty.obj", "file is empty"});
  WriteText(dir / "points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  ExpectThrowWith<FormatError>([&] { ReadMesh(dir / "points.obj"); }, {"points.obj", "no triangle faces"});
  WriteText(dir / "junk.stl", "\x01\x02garbage that is no mesh");
  ExpectThrowWith<FormatError>([&] { ReadMesh(dir / "junk.stl"); }, {"junk.stl"});
}

}  // namespace
}  // namespace vhgrasp::io
