#include "vhgrasp/io/grasps_io.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::io {
namespace {
using testing::ExpectThrowWith;
using testing::TempDir;
using testing::WriteText;

TEST(GraspsIo, ReadsFramePosesAndTCW) {
  TempDir dir;
  WriteText(dir / "g.json", R"({"format": "vhgrasp.grasps/1", "frame": "W", "hand": "armar6",
    "T_CW": [[0,-1,0,1],[1,0,0,2],[0,0,1,3],[0,0,0,1]],
    "grasps": [{"rank": 1, "pose": [[1,0,0,0.1],[0,0,-1,0.2],[0,1,0,0.3],[0,0,0,1]]}]})");
  const GraspsFile f = ReadGrasps(dir / "g.json");
  EXPECT_EQ(f.frame, "W");
  EXPECT_EQ(f.hand, "armar6");
  ASSERT_TRUE(f.T_CW.has_value());
  EXPECT_TRUE(f.T_CW->translation().isApprox(Eigen::Vector3d(1, 2, 3)));
  ASSERT_EQ(f.poses.size(), 1u);
  EXPECT_TRUE((f.poses[0].linear() * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d(0, -1, 0)));
}

TEST(GraspsIo, WrittenPlanReadsBackInTheCloudFrame) {
  TempDir dir;
  GraspsDocument doc;
  doc.hand = "armar6";
  doc.T_CW.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  doc.T_CW.translation() = Eigen::Vector3d(0.1, -0.2, 0.9);
  for (int i = 0; i < 2; ++i) {
    Grasp g;
    g.pose_W.linear() = Eigen::AngleAxisd(0.3 * (i + 1), Eigen::Vector3d::UnitY()).toRotationMatrix();
    g.pose_W.translation() = Eigen::Vector3d(0.01 * i, 0.02, 0.05);
    g.planner = i == 0 ? "skeleton" : "surface";
    g.quality = g.score = 0.1 / (i + 1);
    g.joints["index_mcp"] = 0.4;
    Contact c;
    c.point = Eigen::Vector3d(0.03, 0.0, 0.05);
    c.normal = Eigen::Vector3d(1, 0, 0);
    c.link = "index_distal";
    g.contacts.push_back(c);
    doc.grasps_W.push_back(g);
  }
  doc.timings.Add("S1", 12.5);
  doc.report = "two grasps";
  WriteGrasps(dir / "plan.json", doc);
  const GraspsFile f = ReadGrasps(dir / "plan.json");
  EXPECT_EQ(f.frame, "C");
  EXPECT_EQ(f.hand, "armar6");
  ASSERT_TRUE(f.T_CW.has_value());
  EXPECT_TRUE(f.T_CW->isApprox(doc.T_CW, 1e-12));
  ASSERT_EQ(f.poses.size(), 2U);
  for (int i = 0; i < 2; ++i)
    EXPECT_TRUE(f.poses[static_cast<std::size_t>(i)].isApprox(
        doc.T_CW * doc.grasps_W[static_cast<std::size_t>(i)].pose_W, 1e-12));
  const std::string text = testing::ReadText(dir / "plan.json");
  for (const char* key :
       {"\"grasps_W\"", "\"quaternion_wxyz\"", "\"approach\"", "\"timings_ms\"", "\"report\"", "\"rank\": 2",
        "\"planner\": \"skeleton\"", "\"link\": \"index_distal\"", "\"S1\": 12.5"}) {
    EXPECT_NE(text.find(key), std::string::npos) << key;
  }
}

TEST(GraspsIo, BadFilesNameTheField) {
  TempDir dir;
  WriteText(dir / "f.json", R"({"format": "vhgrasp.grasps/1", "frame": "X", "grasps": []})");
  ExpectThrowWith<FormatError>([&] { ReadGrasps(dir / "f.json"); }, {"f.json: frame", "\"X\""});
  WriteText(
      dir / "p.json",
      R"({"format": "vhgrasp.grasps/1", "frame": "C", "grasps": [{"pose": [[1,0,0,0],[0,1,0,0],[0,0,1,0]]}]})");
  ExpectThrowWith<FormatError>([&] { ReadGrasps(dir / "p.json"); }, {"grasps[0].pose", "4×4"});
  WriteText(
      dir / "r.json",
      R"({"format": "vhgrasp.grasps/1", "frame": "C", "grasps": [{"pose": [[1,1,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]})");
  ExpectThrowWith<FormatError>([&] { ReadGrasps(dir / "r.json"); }, {"grasps[0].pose", "rigid"});
  WriteText(dir / "j.json", "{");
  ExpectThrowWith<FormatError>([&] { ReadGrasps(dir / "j.json"); }, {"not valid JSON"});
  WriteText(dir / "big.json", R"({"format": "vhgrasp.grasps/1", "frame": "C", "grasps": [], "x": 1e999})");
  ExpectThrowWith<FormatError>([&] { ReadGrasps(dir / "big.json"); }, {"big.json", "not valid JSON"});
  ExpectThrowWith<FormatError>([&] { ReadTruth(dir / "big.json"); }, {"big.json", "not valid JSON"});
  ExpectThrowWith<IoError>([&] { ReadGrasps(dir / "missing.json"); }, {"no such file"});
  // An unknown or missing format is refused rather than read as version 1.
  WriteText(dir / "v9.json", R"({"format": "vhgrasp.grasps/9", "frame": "C", "grasps": []})");
  ExpectThrowWith<FormatError>([&] { ReadGrasps(dir / "v9.json"); },
                               {"v9.json: format", "\"vhgrasp.grasps/9\""});
  WriteText(dir / "nof.json", R"({"frame": "C", "grasps": []})");
  ExpectThrowWith<FormatError>([&] { ReadGrasps(dir / "nof.json"); }, {"nof.json: format", "missing"});
}

TEST(GraspsIo, TruthResolvesTheMeshBesideItAndChecksTheScale) {
  TempDir dir;
  WriteText(dir / "t.json", R"({"format": "vhgrasp.truth/1", "mesh": "obj.ply", "scale": 0.5,
    "T_C_object": [[1,0,0,0],[0,1,0,0],[0,0,1,1],[0,0,0,1]]})");
  const Truth t = ReadTruth(dir / "t.json");
  EXPECT_EQ(t.mesh, dir / "obj.ply");
  EXPECT_DOUBLE_EQ(t.scale, 0.5);
  EXPECT_DOUBLE_EQ(t.T_C_object.translation().z(), 1.0);
  WriteText(dir / "s.json", R"({"format": "vhgrasp.truth/1", "mesh": "o.ply", "scale": -1,
    "T_C_object": [[1,0,0,0],[0,1,0,0],[0,0,1,1],[0,0,0,1]]})");
  ExpectThrowWith<FormatError>([&] { ReadTruth(dir / "s.json"); }, {"scale", "(0, 1000]", "found -1"});
  WriteText(dir / "s2.json", R"({"format": "vhgrasp.truth/1", "mesh": "o.ply", "scale": 1e300,
    "T_C_object": [[1,0,0,0],[0,1,0,0],[0,0,1,1],[0,0,0,1]]})");
  ExpectThrowWith<FormatError>([&] { ReadTruth(dir / "s2.json"); },
                               {"s2.json: scale", "(0, 1000]", "1e+300"});
  // Found by tools/fuzz.sh (text_fuzz): a format that is not a string threw nlohmann's type_error.
  WriteText(dir / "f.json", R"({"format": [[1, 0, 0, 0.1], [0, 1, 0, 0.2], [0, 0, 1, 0.3], [0, 0, 0, 1]]})");
  ExpectThrowWith<FormatError>([&] { ReadTruth(dir / "f.json"); },
                               {"f.json: format", "expected \"vhgrasp.truth/1\"", "found [[1"});
  WriteText(dir / "n.json", R"({"mesh": "o.ply"})");
  ExpectThrowWith<FormatError>([&] { ReadTruth(dir / "n.json"); }, {"n.json: format", "found none"});
  // The table plane: optional, 4 finite numbers with a unit normal.
  EXPECT_FALSE(t.table_C.has_value());
  const std::string head = R"({"format": "vhgrasp.truth/1", "mesh": "o.ply",
    "T_C_object": [[1,0,0,0],[0,1,0,0],[0,0,1,1],[0,0,0,1]], "table_C": )";
  WriteText(dir / "p.json", head + "[0, -0.6, -0.8, 0.75]}");
  ASSERT_TRUE(ReadTruth(dir / "p.json").table_C.has_value());
  EXPECT_DOUBLE_EQ((*ReadTruth(dir / "p.json").table_C)(3), 0.75);
  WriteText(dir / "p2.json", head + "[0, 0, 2, 0.75]}");
  ExpectThrowWith<FormatError>([&] { ReadTruth(dir / "p2.json"); }, {"p2.json: table_C", "unit normal", "2"});
  WriteText(dir / "p3.json", head + "[0, 0, 1]}");
  ExpectThrowWith<FormatError>([&] { ReadTruth(dir / "p3.json"); },
                               {"p3.json: table_C", "expected 4 numbers"});
}

TEST(Truth, WritesAndReadsBack) {
  testing::TempDir dir;
  Truth t;
  t.mesh = dir / "meshes" / "obj.ply";
  t.scale = 1.25;
  t.T_C_object.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  t.T_C_object.translation() = Eigen::Vector3d(0.1, -0.2, 0.9);
  t.table_C = Eigen::Vector4d(0.0, -0.6, -0.8, 0.7);
  WriteTruth(dir / "truth.json", t);
  EXPECT_NE(testing::ReadText(dir / "truth.json").find("\"mesh\": \"meshes/obj.ply\""), std::string::npos);
  const Truth r = ReadTruth(dir / "truth.json");
  EXPECT_EQ(std::filesystem::weakly_canonical(r.mesh), std::filesystem::weakly_canonical(t.mesh));
  EXPECT_EQ(r.scale, 1.25);
  ASSERT_TRUE(r.table_C.has_value());
  EXPECT_TRUE(r.table_C->isApprox(*t.table_C, 1e-12));
  EXPECT_TRUE(r.T_C_object.matrix().isApprox(t.T_C_object.matrix(), 1e-15));
}

}  // namespace
}  // namespace vhgrasp::io
