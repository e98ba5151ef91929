#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <thread>

#include "test_util.hpp"
#include "vhgrasp/core/convex_hull_2d.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/point_cloud.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/core/timer.hpp"
#include "vhgrasp/core/triangle_mesh.hpp"

namespace vhgrasp {
namespace {
using testing::ExpectThrowWith;

TEST(Rng, SameSeedAndStreamGiveTheSameSequence) {
  Rng a(42, 7);
  Rng b(42, 7);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a.NextU64(), b.NextU64());
}

TEST(Rng, DifferentStreamsOrSeedsDiffer) {
  Rng a(42, 0);
  Rng b(42, 1);
  Rng c(43, 0);
  int equal_ab = 0;
  int equal_ac = 0;
  for (int i = 0; i < 1000; ++i) {
    const auto x = a.NextU64();
    equal_ab += x == b.NextU64();
    equal_ac += x == c.NextU64();
  }
  EXPECT_EQ(equal_ab, 0);
  EXPECT_EQ(equal_ac, 0);
}

TEST(Rng, UniformAndNormalHaveTheirMoments) {
  Rng rng(1);
  const int n = 200000;
  double sum_u = 0;
  double sum_n = 0;
  double sum_n2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum_u += u;
    const double g = rng.Normal(2.0, 3.0);
    sum_n += g;
    sum_n2 += g * g;
  }
  EXPECT_NEAR(sum_u / n, 0.5, 0.005);
  const double mean = sum_n / n;
  EXPECT_NEAR(mean, 2.0, 0.03);
  EXPECT_NEAR(std::sqrt(sum_n2 / n - mean * mean), 3.0, 0.03);
}

TEST(Rng, UniformIntCoversItsInclusiveRangeOnly) {
  Rng rng(5);
  std::set<std::int64_t> seen;
  for (int i = 0; i < 10000; ++i) {
    const auto v = rng.UniformInt(-3, 4);
    ASSERT_GE(v, -3);
    ASSERT_LE(v, 4);
    seen.insert(v);
  }
  EXPECT_EQ(seen.size(), 8u);
  ExpectThrowWith<InvalidArgument>([&] { rng.UniformInt(2, 1); }, {"hi < lo"});
}

TEST(Rng, UnitVectorsAndRotationsAreUniform) {
  Rng rng(9);
  Eigen::Vector3d mean_v = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_r = Eigen::Vector3d::Zero();
  const int n = 50000;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d v = rng.UnitVector();
    ASSERT_NEAR(v.norm(), 1.0, 1e-12);
    mean_v += v / n;
    const Eigen::Quaterniond q = rng.UniformRotation();
    ASSERT_NEAR(q.norm(), 1.0, 1e-12);
    mean_r += (q * Eigen::Vector3d::UnitX()) / n;
  }
  // For uniform directions the mean is 0 with standard error 1/sqrt(3n) ≈ 0.0026 per axis.
  EXPECT_LT(mean_v.norm(), 0.015);
  EXPECT_LT(mean_r.norm(), 0.015);
}

TEST(Timings, AccumulatesByNameInInsertionOrder) {
  Timings t;
  t.Add("b", 1.5);
  t.Add("a", 2.0);
  t.Add("b", 0.5);
  ASSERT_EQ(t.entries().size(), 2u);
  EXPECT_EQ(t.entries()[0].first, "b");
  EXPECT_DOUBLE_EQ(t.Get("b"), 2.0);
  EXPECT_DOUBLE_EQ(t.Get("missing"), 0.0);
  EXPECT_FALSE(t.Has("missing"));
  EXPECT_DOUBLE_EQ(t.TotalMs(), 4.0);
}

TEST(ScopedTimer, RecordsOnceWhenStoppedEarly) {
  Timings t;
  {
    ScopedTimer timer(t, "step");
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const double ms = timer.Stop();
    EXPECT_GE(ms, 4.0);
  }  // the destructor must not add a second time
  ASSERT_EQ(t.entries().size(), 1u);
  EXPECT_GE(t.Get("step"), 4.0);
  EXPECT_LT(t.Get("step"), 1000.0);
}

TEST(PointCloud, ValidateRejectsAttributeOfWrongSize) {
  PointCloud cloud;
  cloud.points = Eigen::Matrix3Xf::Random(3, 4);
  cloud.normals = Eigen::Matrix3Xf::Random(3, 3);
  ExpectThrowWith<InvalidArgument>([&] { cloud.Validate(); }, {"normals has 3 entries", "(4)"});
}

TEST(PointCloud, SelectKeepsAttributesAndRejectsBadIndex) {
  PointCloud cloud;
  cloud.points = Eigen::Matrix3Xf::Random(3, 5);
  cloud.normals = Eigen::Matrix3Xf::Random(3, 5);
  cloud.sources = {PointSource::kVisual, PointSource::kTactile, PointSource::kVisual, PointSource::kVisual,
                   PointSource::kTactile};
  const PointCloud sub = cloud.Select({4, 1});
  ASSERT_EQ(sub.size(), 2);
  EXPECT_EQ(sub.points.col(0), cloud.points.col(4));
  EXPECT_EQ(sub.normals.col(1), cloud.normals.col(1));
  EXPECT_EQ(sub.sources[0], PointSource::kTactile);
  ExpectThrowWith<InvalidArgument>([&] { cloud.Select({5}); }, {"index 5"});
}

TEST(PointCloud, TransformedRotatesNormalsAndMovesTheSensor) {
  PointCloud cloud;
  cloud.points = Eigen::Matrix3Xf(3, 1);
  cloud.points << 1, 0, 0;
  cloud.normals = cloud.points;
  cloud.sensor_origin = Eigen::Vector3f(0, 0, 1);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(EIGEN_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0, 0, 2);
  const PointCloud out = Transformed(cloud, T);
  EXPECT_TRUE(out.points.col(0).isApprox(Eigen::Vector3f(0, 1, 2), 1e-6F));
  EXPECT_TRUE(out.normals.col(0).isApprox(Eigen::Vector3f(0, 1, 0), 1e-6F));  // rotated, not translated
  EXPECT_TRUE(out.sensor_origin.isApprox(Eigen::Vector3f(0, 0, 3), 1e-6F));
}

TEST(PointSource, RoundTripsThroughText) {
  EXPECT_EQ(ParsePointSource(ToString(PointSource::kTactile)), PointSource::kTactile);
  ExpectThrowWith<InvalidArgument>([] { ParsePointSource("haptic"); }, {"'haptic'", "visual"});
}

TEST(TriangleMesh, ValidateRejectsFaceIndexOutOfRange) {
  TriangleMesh mesh;
  mesh.vertices = Eigen::Matrix3Xf::Zero(3, 3);
  mesh.faces = Eigen::Matrix3Xi(3, 1);
  mesh.faces << 0, 1, 3;
  ExpectThrowWith<InvalidArgument>([&] { mesh.Validate(); }, {"face 0", "vertex 3", "[0, 3)"});
}

TEST(Errors, NumbersAreFormattedShortestOrWithFixedDecimals) {
  EXPECT_EQ(FormatValue(0.1), "0.1");
  EXPECT_EQ(FormatValue(-1.0), "-1");
  EXPECT_EQ(FormatFixed(12.34, 1), "12.3");
  EXPECT_EQ(FormatFixed(0.0049, 2), "0.00");
  EXPECT_EQ(FormatFixed(-2.5, 0), "-2");  // round half to even, as printf
  EXPECT_EQ(FormatFixed(86.0, 0), "86");
}

TEST(Errors, MessagesNameTheFileThePlaceAndTheLayer) {
  const FormatError f("scene.pcd", "line 12, column 3 (z)", "expected a number, found 'abc'");
  EXPECT_STREQ(f.what(), "scene.pcd: line 12, column 3 (z): expected a number, found 'abc'");
  EXPECT_EQ(f.where(), "line 12, column 3 (z)");
  const IoError io("a/b.ply", "no such file");
  EXPECT_STREQ(io.what(), "a/b.ply: no such file");
  EXPECT_EQ(io.path(), "a/b.ply");
  const ModelError m("conv1", "864 weights", "863");
  EXPECT_STREQ(m.what(), "layer 'conv1': expected 864 weights, found 863");
  const NotFoundError n("S1", "no plane");
  EXPECT_STREQ(n.what(), "S1: no plane");
  EXPECT_NE(dynamic_cast<const Error*>(&f), nullptr);
}

}  // namespace
}  // namespace vhgrasp

namespace vhgrasp {
namespace {

TEST(ConvexHull2D, SquareWithInteriorAndCollinearPointsGivesItsFourCornersCounterClockwise) {
  std::vector<Eigen::Vector2d> pts = {{0, 0}, {2, 0}, {2, 2}, {0, 2}, {1, 1}, {1, 0}, {0.5, 1.5}, {2, 2}};
  const auto hull = ConvexHull2D(pts);
  ASSERT_EQ(hull.size(), 4u);
  double area2 = 0.0;  // shoelace: positive for counter-clockwise
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const auto& a = hull[i];
    const auto& b = hull[(i + 1) % hull.size()];
    area2 += a.x() * b.y() - a.y() * b.x();
  }
  EXPECT_DOUBLE_EQ(area2 / 2, 4.0);
  EXPECT_TRUE(InsideConvexPolygon(hull, {1, 1}));
  EXPECT_TRUE(InsideConvexPolygon(hull, {2, 1}));  // on an edge
  EXPECT_FALSE(InsideConvexPolygon(hull, {2.001, 1}));
  EXPECT_FALSE(InsideConvexPolygon(hull, {-0.5, -0.5}));
  EXPECT_EQ(ConvexHull2D({{0, 0}, {1, 1}, {2, 2}}).size(), 2u);  // collinear: its two ends
}

TEST(ConvexHull2D, InsideTestAgreesWithBruteForceOnRandomPolygons) {
  Rng rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Eigen::Vector2d> pts;
    for (int i = 0; i < 30; ++i) pts.emplace_back(rng.Normal(), rng.Normal());
    const auto hull = ConvexHull2D(pts);
    for (const auto& p : pts) EXPECT_TRUE(InsideConvexPolygon(hull, p));  // every input point is inside
    for (int q = 0; q < 200; ++q) {
      const Eigen::Vector2d p(rng.Uniform(-3, 3), rng.Uniform(-3, 3));
      bool inside = true;  // oracle: on the left of every edge
      for (std::size_t i = 0; i < hull.size(); ++i) {
        const auto& a = hull[i];
        const auto& b = hull[(i + 1) % hull.size()];
        inside = inside && (b - a).x() * (p - a).y() - (b - a).y() * (p - a).x() >= 0.0;
      }
      EXPECT_EQ(InsideConvexPolygon(hull, p), inside);
    }
  }
}

}  // namespace
}  // namespace vhgrasp
