#include "vhgrasp/io/contacts_io.hpp"

#include <gtest/gtest.h>

#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::io {
namespace {
using testing::ExpectThrowWith;
using testing::TempDir;
using testing::WriteText;

TEST(ContactsIo, ReadsPointsWithAndWithoutNormals) {
  TempDir dir;
  WriteText(dir / "a.csv", "x,y,z\n0.1,0.2,0.3\n\n# a comment\n-1, 2.5e-2 ,3\n");
  const auto a = ReadContacts(dir / "a.csv");
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[1].point, Eigen::Vector3d(-1, 0.025, 3));
  EXPECT_FALSE(a[0].normal.has_value());
  WriteText(dir / "b.csv", "x,y,z,nx,ny,nz\r\n0,0,0,0,0,1.005\r\n");
  const auto b = ReadContacts(dir / "b.csv");
  ASSERT_EQ(b.size(), 1u);
  ASSERT_TRUE(b[0].normal.has_value());
  EXPECT_NEAR(b[0].normal->norm(), 1.0, 1e-12);  // renormalized
}

TEST(ContactsIo, RoundTripKeepsValues) {
  TempDir dir;
  std::vector<Contact> contacts(2);
  contacts[0].point = Eigen::Vector3d(0.123456789, -2, 3);
  contacts[0].normal = Eigen::Vector3d(0, 1, 0);
  contacts[1].point = Eigen::Vector3d(4, 5, 6);
  contacts[1].normal = Eigen::Vector3d(1, 0, 0);
  WriteContacts(dir / "c.csv", contacts);
  const auto back = ReadContacts(dir / "c.csv");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_NEAR(back[0].point.x(), 0.123456789, 1e-9);
  EXPECT_EQ(*back[1].normal, Eigen::Vector3d(1, 0, 0));
}

TEST(ContactsIo, BadInputNamesLineAndColumn) {
  TempDir dir;
  WriteText(dir / "h.csv", "a,b,c\n1,2,3\n");
  ExpectThrowWith<FormatError>([&] { ReadContacts(dir / "h.csv"); },
                               {"h.csv", "line 1", "expected the header"});
  WriteText(dir / "n.csv", "x,y,z\n1,2,3\n4,five,6\n");
  ExpectThrowWith<FormatError>([&] { ReadContacts(dir / "n.csv"); }, {"line 3, column 2 (y)", "'five'"});
  WriteText(dir / "c.csv", "x,y,z\n1,2\n");
  ExpectThrowWith<FormatError>([&] { ReadContacts(dir / "c.csv"); },
                               {"line 2", "expected 3 cells", "found 2"});
  WriteText(dir / "u.csv", "x,y,z,nx,ny,nz\n1,2,3,0,0,2\n");
  ExpectThrowWith<FormatError>([&] { ReadContacts(dir / "u.csv"); }, {"line 2", "unit normal", "length 2"});
  WriteText(dir / "i.csv", "x,y,z\n1,nan,3\n");
  ExpectThrowWith<FormatError>([&] { ReadContacts(dir / "i.csv"); }, {"column 2 (y)", "finite number"});
  WriteText(dir / "e.csv", "");
  ExpectThrowWith<FormatError>([&] { ReadContacts(dir / "e.csv"); }, {"file is empty"});
  ExpectThrowWith<IoError>([&] { ReadContacts(dir / "missing.csv"); }, {"no such file"});
  // A touch at 1e30 m blamed the cloud and a GPIS option; now its line.
  WriteText(dir / "far.csv", "x,y,z\n0,0,0.5\n1e30,0,0\n");
  ExpectThrowWith<FormatError>([&] { ReadContacts(dir / "far.csv"); },
                               {"far.csv: line 3", "within 100 m", "1e+30"});
}

TEST(ContactsIo, AByteOrderMarkBeforeTheHeaderIsSkipped) {
  TempDir dir;
  WriteText(dir / "bom.csv", "\xEF\xBB\xBFx,y,z\r\n0.05,0.05,0.95\r\n");
  const auto c = ReadContacts(dir / "bom.csv");
  ASSERT_EQ(c.size(), 1U);
  EXPECT_EQ(c[0].point, Eigen::Vector3d(0.05, 0.05, 0.95));
  // Only before the header: one inside a data line is still an error naming it.
  WriteText(dir / "bom2.csv",
            "x,y,z\n\xEF\xBB\xBF"
            "0.05,0.05,0.95\n");
  ExpectThrowWith<FormatError>([&] { ReadContacts(dir / "bom2.csv"); }, {"line 2, column 1 (x)"});
}

}  // namespace
}  // namespace vhgrasp::io
