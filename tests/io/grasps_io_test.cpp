#include "vhgrasp/io/grasps_io.hpp"

#include <gtest/gtest.h>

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

TEST(GraspsIo, BadFilesNameTheField) {
  TempDir dir;
  WriteText(dir / "f.json", R"({"frame": "X", "grasps": []})");
  ExpectThrowWith<FormatError>([&] { ReadGrasps(dir / "f.json"); }, {"f.json: frame", "\"X\""});
  WriteText(dir / "p.json", R"({"frame": "C", "grasps": [{"pose": [[1,0,0,0],[0,1,0,0],[0,0,1,0]]}]})");
  ExpectThrowWith<FormatError>([&] { ReadGrasps(dir / "p.json"); }, {"grasps[0].pose", "4×4"});
  WriteText(dir / "r.json",
            R"({"frame": "C", "grasps": [{"pose": [[1,1,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]})");
  ExpectThrowWith<FormatError>([&] { ReadGrasps(dir / "r.json"); }, {"grasps[0].pose", "rigid"});
  WriteText(dir / "j.json", "{");
  ExpectThrowWith<FormatError>([&] { ReadGrasps(dir / "j.json"); }, {"not valid JSON"});
  ExpectThrowWith<IoError>([&] { ReadGrasps(dir / "missing.json"); }, {"no such file"});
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
  ExpectThrowWith<FormatError>([&] { ReadTruth(dir / "s.json"); }, {"scale", "> 0"});
}

}  // namespace
}  // namespace vhgrasp::io
