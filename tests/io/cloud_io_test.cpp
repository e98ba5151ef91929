#include "vhgrasp/io/cloud_io.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/io/atomic_write.hpp"

namespace vhgrasp::io {
namespace {
using testing::ExpectThrowWith;
using testing::ReadText;
using testing::TempDir;
using testing::WriteText;

PointCloud SampleCloud(bool normals, bool colors) {
  PointCloud c;
  c.points = Eigen::Matrix3Xf::Random(3, 50);
  if (normals) c.normals = Eigen::Matrix3Xf::Random(3, 50).colwise().normalized();
  if (colors) c.colors = (Eigen::Matrix3Xf::Random(3, 50).array().abs() * 255).cast<std::uint8_t>().matrix();
  c.sensor_origin = Eigen::Vector3f(0.1F, -0.2F, 0.3F);
  c.sensor_orientation = Eigen::Quaternionf(Eigen::AngleAxisf(0.3F, Eigen::Vector3f::UnitY()));
  return c;
}

void ExpectSameCloud(const PointCloud& a, const PointCloud& b, float tol) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_TRUE(a.points.isApprox(b.points, tol));
  ASSERT_EQ(a.has_normals(), b.has_normals());
  if (a.has_normals()) {
    EXPECT_TRUE(a.normals.isApprox(b.normals, tol));
  }
  ASSERT_EQ(a.has_colors(), b.has_colors());
  if (a.has_colors()) {
    EXPECT_EQ(a.colors, b.colors);
  }
  EXPECT_TRUE(a.sensor_origin.isApprox(b.sensor_origin, 1e-5F));
  EXPECT_TRUE(a.sensor_orientation.isApprox(b.sensor_orientation, 1e-5F));
}

class CloudRoundTrip : public ::testing::TestWithParam<PcdEncoding> {};

TEST_P(CloudRoundTrip, PcdKeepsPointsNormalsColoursAndViewpoint) {
  TempDir dir;
  const PointCloud cloud = SampleCloud(true, true);
  WriteCloud(dir / "c.pcd", cloud, GetParam());
  const CloudReadResult r = ReadCloud(dir / "c.pcd");
  EXPECT_EQ(r.points_in_file, 50u);
  EXPECT_EQ(r.dropped_non_finite, 0u);
  ExpectSameCloud(cloud, r.cloud, 1e-6F);
  EXPECT_NE(ReadText(dir / "c.pcd").find("DATA " + std::string(ToString(GetParam()))), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(AllEncodings, CloudRoundTrip,
                         ::testing::Values(PcdEncoding::kAscii, PcdEncoding::kBinary,
                                           PcdEncoding::kBinaryCompressed));

TEST(CloudIo, PlyRoundTripKeepsPointsAndNormals) {
  TempDir dir;
  PointCloud cloud = SampleCloud(true, true);
  // PLY has no VIEWPOINT: the sensor pose is not stored.
  cloud.sensor_origin.setZero();
  cloud.sensor_orientation.setIdentity();
  WriteCloud(dir / "c.ply", cloud);
  ExpectSameCloud(cloud, ReadCloud(dir / "c.ply").cloud, 1e-6F);
}

TEST(CloudIo, AsciiPcdWithNansDropsAndCountsThem) {
  TempDir dir;
  WriteText(dir / "n.pcd",
            "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 2\n"
            "VIEWPOINT 1 2 3 1 0 0 0\nPOINTS 4\nDATA ascii\n1 2 3\nnan nan nan\n4 5 6\n7 nan 9\n");
  const CloudReadResult r = ReadCloud(dir / "n.pcd");
  EXPECT_EQ(r.points_in_file, 4u);
  EXPECT_EQ(r.dropped_non_finite, 2u);
  EXPECT_EQ(r.height, 2);
  ASSERT_EQ(r.cloud.size(), 2);
  EXPECT_EQ(r.cloud.points.col(1), Eigen::Vector3f(4, 5, 6));
  EXPECT_EQ(r.cloud.sensor_origin, Eigen::Vector3f(1, 2, 3));
}

const char* kHeader3 =
    "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\n";

TEST(CloudIo, MissingFileIsAnIoError) {
  ExpectThrowWith<IoError>([] { ReadCloud("/nonexistent/scene.pcd"); },
                           {"/nonexistent/scene.pcd", "no such file"});
}

TEST(CloudIo, EmptyFileIsAFormatError) {
  TempDir dir;
  WriteText(dir / "e.pcd", "");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "e.pcd"); }, {"e.pcd", "file is empty"});
}

TEST(CloudIo, AsciiLineWithWrongFieldCountNamesTheLine) {
  TempDir dir;
  WriteText(dir / "w.pcd", std::string(kHeader3) + "DATA ascii\n1 2 3\n4 5\n7 8 9\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "w.pcd"); },
                               {"w.pcd", "line 11", "expected 3 values", "found 2"});
}

TEST(CloudIo, AsciiNonNumericValueNamesLineColumnAndField) {
  TempDir dir;
  WriteText(dir / "a.pcd", std::string(kHeader3) + "DATA ascii\n1 2 3\n4 abc 6\n7 8 9\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "a.pcd"); }, {"line 11, column 2 (y)", "'abc'"});
}

TEST(CloudIo, AnIntegerLabelFieldIsReadPerFinitePoint) {
  TempDir dir;
  const std::string header =
      "VERSION 0.7\nFIELDS label x y z\nSIZE 4 4 4 4\nTYPE U F F F\nCOUNT 1 1 1 1\nWIDTH 3\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\n";
  WriteText(dir / "l.pcd", header + "DATA ascii\n21 1 2 3\n0 nan nan nan\n35 4 5 6\n");
  const auto r = ReadCloud(dir / "l.pcd");
  EXPECT_EQ(r.labels, (std::vector<std::uint32_t>{21, 35}));  // the NaN point's label is dropped with it
  EXPECT_TRUE(ReadCloud(dir / "l.pcd").cloud.size() == 2);
  std::string floating = header;
  floating.replace(floating.find("TYPE U"), 6, "TYPE F");
  WriteText(dir / "f.pcd", floating + "DATA ascii\n21 1 2 3\n0 1 1 1\n35 4 5 6\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "f.pcd"); }, {"f.pcd", "field label", "integer"});
  std::string signed_label = header;
  signed_label.replace(signed_label.find("TYPE U"), 6, "TYPE I");
  WriteText(dir / "s.pcd", signed_label + "DATA ascii\n21 1 2 3\n-4 1 1 1\n35 4 5 6\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "s.pcd"); }, {"point 1, field label", "found -4"});
  WriteText(dir / "n.pcd", std::string(kHeader3) + "DATA ascii\n1 2 3\n4 5 6\n7 8 9\n");
  EXPECT_TRUE(ReadCloud(dir / "n.pcd").labels.empty());
}

TEST(CloudIo, AsciiWithTooFewLinesIsTruncated) {
  TempDir dir;
  WriteText(dir / "t.pcd", std::string(kHeader3) + "DATA ascii\n1 2 3\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "t.pcd"); },
                               {"truncated", "expected 3 points, found 1"});
}

TEST(CloudIo, AsciiRowsBeyondPointsAreReadAsTheHeaderSaysAndWarnedOf) {
  TempDir dir;
  WriteText(dir / "x.pcd", std::string(kHeader3) + "DATA ascii\n1 2 3\n4 5 6\n7 8 9\n\n10 11 12\n13 14 15\n");
  const CloudReadResult r = ReadCloud(dir / "x.pcd");
  EXPECT_EQ(r.cloud.size(), 3);
  ASSERT_EQ(r.warnings.size(), 1U);
  EXPECT_NE(r.warnings[0].find("x.pcd: line 14: 2 data line(s) after the 3 points"), std::string::npos)
      << r.warnings[0];
  WriteText(dir / "ok.pcd", std::string(kHeader3) + "DATA ascii\n1 2 3\n4 5 6\n7 8 9\n\n");
  EXPECT_TRUE(ReadCloud(dir / "ok.pcd").warnings.empty());
}

TEST(CloudIo, ACountTheFileCannotHoldIsRefusedBeforeAnythingIsSizedByIt) {
  // COUNT 1e9 once grew the reader to 8.4 GB (a name per value) before any size check.
  TempDir dir;
  const std::string head = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n";
  WriteText(dir / "c.pcd", head + "COUNT 1 1 1000000000\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n0 0 0\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "c.pcd"); },
                               {"c.pcd", "line 5 (COUNT)", "field z", "1000000000", "can hold"});
  WriteText(dir / "d.pcd", head + "COUNT 1 1 1000\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n0 0 0\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "d.pcd"); }, {"d.pcd", "a point of 1002 values"});
}

TEST(CloudIo, TruncatedBinaryDataNamesTheBytes) {
  TempDir dir;
  WriteCloud(dir / "b.pcd", SampleCloud(false, false), PcdEncoding::kBinary);
  // PCL pads binary files to whole pages, so cut inside the point data itself.
  const std::string full = ReadText(dir / "b.pcd");
  const auto data = full.find("DATA binary\n") + std::string("DATA binary\n").size();
  WriteText(dir / "b.pcd", full.substr(0, data + 500));
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "b.pcd"); },
                               {"truncated binary data", "expected 600 bytes (50 points × 12)", "found 500"});
}

TEST(CloudIo, TruncatedCompressedDataIsAFormatError) {
  TempDir dir;
  WriteCloud(dir / "c.pcd", SampleCloud(true, false), PcdEncoding::kBinaryCompressed);
  const std::string full = ReadText(dir / "c.pcd");
  const auto data = full.find("DATA binary_compressed\n") + std::string("DATA binary_compressed\n").size();
  WriteText(dir / "c.pcd", full.substr(0, data + 8 + 40));
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "c.pcd"); }, {"truncated binary_compressed data"});
}

TEST(CloudIo, HeaderDefectsNameTheLine) {
  TempDir dir;
  WriteText(
      dir / "s.pcd",
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "s.pcd"); },
                               {"line 3 (SIZE)", "expected 3 values", "found 2"});
  WriteText(dir / "p.pcd",
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nPOINTS 3\nDATA ascii\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "p.pcd"); },
                               {"line 7 (POINTS)", "expected WIDTH × HEIGHT = 2"});
  WriteText(dir / "x.pcd",
            "VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "x.pcd"); }, {"missing the field 'z'"});
  WriteText(dir / "np.pcd",
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nDATA ascii\n1 2 3\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "np.pcd"); }, {"missing the POINTS line"});
  WriteText(dir / "g.pcd", "hello world\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "g.pcd"); },
                               {"line 1", "expected a PCD header keyword"});
}

TEST(CloudIo, CloudOfOnlyNansIsAFormatError) {
  TempDir dir;
  WriteText(dir / "nan.pcd", std::string(kHeader3) + "DATA ascii\nnan nan nan\nnan 1 2\n1 inf 2\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "nan.pcd"); }, {"no finite point", "all 3 points"});
}

TEST(CloudIo, UnknownExtensionIsAFormatError) {
  TempDir dir;
  WriteText(dir / "c.xyz", "1 2 3\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "c.xyz"); }, {"'.xyz'", "expected .pcd or .ply"});
}

TEST(CloudIo, AFloatFieldOfTwoBytesIsAFormatError) {
  // Found by tools/fuzz.sh (cloud_fuzz): PCL sized a buffer from garbage for SIZE 2 with TYPE F.
  TempDir dir;
  WriteText(dir / "f.pcd",
            "VERSION 0.7\nFIELDS x y z\nSIZE 2 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
            "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n1 2 3\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "f.pcd"); },
                               {"f.pcd: line 3 (SIZE)", "field x of TYPE F", "expected SIZE 4 or 8", "'2'"});
  // Found the same way: WIDTH × HEIGHT overflowed a 64-bit integer.
  WriteText(dir / "h.pcd",
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\n"
            "HEIGHT 7015607419526039320\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n1 2 3\n");
  ExpectThrowWith<FormatError>(
      [&] { ReadCloud(dir / "h.pcd"); },
      {"h.pcd: line 7 (HEIGHT)", "3 × 7015607419526039320", "more than any file holds"});
}

TEST(CloudIo, HeaderLinesAfterDataAndRepeatedOrMisorderedKeywordsAreFormatErrors) {
  // Found by tools/fuzz.sh (cloud_fuzz): PCL's header parser reads on past DATA and applies a FIELDS, SIZE,
  // COUNT or POINTS line it finds at the start of the data; these crashed it (out of bounds, a 12 GB
  // allocation) while the data were read from after the DATA line.
  TempDir dir;
  const std::string head =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\n"
      "DATA binary\n";
  std::string body(24, '\0');
  const float values[6] = {1, 2, 3, 4, 5, 6};
  std::memcpy(body.data(), values, sizeof(values));
  for (const std::string after :
       {"SIZE 8 8 8\n", "COUNT 1000000 1 1\n", "POINTS 3000000000\n", "\n#c\nFIELDS x\n"}) {
    WriteText(dir / "a.pcd", head + after + body);
    const std::string line = after[0] == '\n' ? "line 12" : "line 10";
    ExpectThrowWith<FormatError>(
        [&] { ReadCloud(dir / "a.pcd"); },
        {"a.pcd: " + line, "after the DATA line of line 9", "read it as part of the header"});
  }
  // Data whose first line only looks like a comment is read as PCL reads it: from after the DATA line.
  std::string hash_body = body;
  hash_body[0] = '#';
  WriteText(dir / "h.pcd", head + hash_body);
  const CloudReadResult r = ReadCloud(dir / "h.pcd");
  ASSERT_EQ(r.cloud.size(), 2);
  EXPECT_EQ(r.cloud.points(2, 1), 6.0F);
  // Each keyword once, in the format's order.
  WriteText(dir / "d.pcd",
            "VERSION 0.7\nFIELDS x y z w\nSIZE 4 4 4 4\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\n"
            "HEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "d.pcd"); },
                               {"d.pcd: line 4", "a second FIELDS line (the first is line 2)"});
  WriteText(
      dir / "o.pcd",
      "VERSION 0.7\nFIELDS x y z\nTYPE F F F\nSIZE 4 4 4\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "o.pcd"); },
                               {"o.pcd: line 4", "SIZE after TYPE (line 3)"});
}

TEST(CloudIo, PlyDefectsAreFormatErrors) {
  TempDir dir;
  WriteCloud(dir / "t.ply", SampleCloud(false, false));
  const std::string full = ReadText(dir / "t.ply");
  WriteText(dir / "t.ply", full.substr(0, full.size() - 200));
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "t.ply"); }, {"truncated binary data"});
  WriteText(dir / "a.ply",
            "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
            "end_header\n1 2 3\n4 5\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "a.ply"); }, {"line 9", "expected 3 values"});
  WriteText(dir / "m.ply", "plx\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "m.ply"); }, {"line 1", "expected the PLY magic"});
  // Found by tools/fuzz.sh (cloud_fuzz): PCL's reader aborts (an assert) on an indented obj_info line.
  WriteText(dir / "i.ply",
            "ply\nformat ascii 1.0\n obj_info x\nelement vertex 1\nproperty float x\nproperty float y\n"
            "property float z\nend_header\n1 2 3\n");
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "i.ply"); },
                               {"i.ply: line 3", "header keyword at the start of the line", "' obj_info x'"});
  // Found the same way: PCL loops over every instance of an element, even one without a property, and ignores
  // lines it does not know ("element veetrx 3123709040415" hung it).
  const std::string tail =
      "element vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n";
  WriteText(dir / "h.ply", "ply\nformat ascii 1.0\nelement junk 3123709040415\n" + tail);
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "h.ply"); },
                               {"h.ply: line 3", "element 'junk'", "more than a file of"});
  WriteText(dir / "e.ply", "ply\nformat ascii 1.0\nelement junk 2\n" + tail);
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "e.ply"); },
                               {"e.ply: line 3", "element 'junk' has 2 instances but no property"});
  WriteText(dir / "k.ply", "ply\nformat ascii 1.0\nWIDTH 3\n" + tail);
  ExpectThrowWith<FormatError>([&] { ReadCloud(dir / "k.ply"); },
                               {"k.ply: line 3", "expected a PLY header keyword", "'WIDTH'"});
  // The same line unindented is read.
  WriteText(dir / "o.ply",
            "ply\nformat ascii 1.0\nobj_info x\nelement vertex 1\nproperty float x\nproperty float y\n"
            "property float z\nend_header\n1 2 3\n");
  EXPECT_EQ(ReadCloud(dir / "o.ply").cloud.size(), 1);
}

TEST(AtomicWrite, FailedWriteLeavesNeitherTargetNorTemporary) {
  TempDir dir;
  EXPECT_THROW(WriteFileAtomically(dir / "out.pcd",
                                   [](const std::filesystem::path& tmp) {
                                     WriteText(tmp, "half");
                                     throw IoError(tmp, "disk full");
                                   }),
               IoError);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(AtomicWrite, ReplacesAnExistingFileOnlyWhenDone) {
  TempDir dir;
  WriteText(dir / "out.txt", "old");
  WriteFileAtomically(dir / "out.txt", [&](const std::filesystem::path& tmp) {
    EXPECT_EQ(ReadText(dir / "out.txt"), "old");  // untouched while writing
    WriteText(tmp, "new");
  });
  EXPECT_EQ(ReadText(dir / "out.txt"), "new");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1);
}

TEST(AtomicWrite, MissingFolderIsAnIoError) {
  ExpectThrowWith<IoError>([] { WriteCloud("/nonexistent/dir/c.pcd", SampleCloud(false, false)); },
                           {"/nonexistent/dir/c.pcd", "does not exist"});
}

}  // namespace
}  // namespace vhgrasp::io
