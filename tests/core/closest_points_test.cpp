#include "vhgrasp/core/closest_points.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace vhgrasp {
namespace {

using Eigen::Vector3d;

/// Oracle for a point and a triangle: the nearest of a dense barycentric grid, refined by shrinking the grid
/// around the best sample.
double BruteForcePointTriangle(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  double best = std::numeric_limits<double>::infinity();
  double u0 = 0.0, v0 = 0.0, span = 1.0;
  for (int round = 0; round < 6; ++round) {
    constexpr int kN = 40;
    double bu = u0, bv = v0;
    for (int i = 0; i <= kN; ++i) {
      for (int k = 0; k <= kN; ++k) {
        const double u =
            std::clamp(u0 + span * (static_cast<double>(i) / kN - (round ? 0.5 : 0.0)), 0.0, 1.0);
        const double v =
            std::clamp(v0 + span * (static_cast<double>(k) / kN - (round ? 0.5 : 0.0)), 0.0, 1.0);
        if (u + v > 1.0) continue;
        const double d = (a + u * (b - a) + v * (c - a) - p).norm();
        if (d < best) {
          best = d;
          bu = u;
          bv = v;
        }
      }
    }
    u0 = bu;
    v0 = bv;
    span *= 0.1;
  }
  return best;
}

/// The minimum over s in [0, 1] of a convex function, by golden-section search (ends included).
template <class F>
double MinimizeConvex(F&& f) {
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 200; ++i) {
    const double m1 = hi - g * (hi - lo);
    const double m2 = lo + g * (hi - lo);
    if (f(m1) < f(m2)) {
      hi = m2;
    } else {
      lo = m1;
    }
  }
  return std::min({f(0.0), f(1.0), f(0.5 * (lo + hi))});
}

/// Oracle for a segment and a triangle: the distance from the segment's point at s to the triangle is convex
/// in s.
double GoldenSegmentTriangle(const Vector3d& p0, const Vector3d& p1, const Vector3d& a, const Vector3d& b,
                             const Vector3d& c) {
  return MinimizeConvex(
      [&](double s) { return ClosestPointsPointTriangle(p0 + s * (p1 - p0), a, b, c).distance; });
}

Vector3d RandomPoint(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return {u(rng), u(rng), u(rng)};
}

TEST(ClosestPoints, PointTriangleMatchesAnalyticRegions) {
  const Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  // Above the face: straight down.
  auto r = ClosestPointsPointTriangle(Vector3d(0.2, 0.3, 0.5), a, b, c);
  EXPECT_NEAR(r.distance, 0.5, 1e-15);
  EXPECT_TRUE(r.on_second.isApprox(Vector3d(0.2, 0.3, 0), 1e-15));
  // Beyond vertex b, beyond edge b–c (the hypotenuse), beyond edge a–b.
  r = ClosestPointsPointTriangle(Vector3d(2, -1, 0), a, b, c);
  EXPECT_TRUE(r.on_second.isApprox(b, 1e-15));
  EXPECT_NEAR(r.distance, std::sqrt(2.0), 1e-15);
  r = ClosestPointsPointTriangle(Vector3d(1, 1, 0), a, b, c);
  EXPECT_TRUE(r.on_second.isApprox(Vector3d(0.5, 0.5, 0), 1e-15));
  EXPECT_NEAR(r.distance, std::sqrt(0.5), 1e-15);
  r = ClosestPointsPointTriangle(Vector3d(0.3, -2, 1), a, b, c);
  EXPECT_TRUE(r.on_second.isApprox(Vector3d(0.3, 0, 0), 1e-15));
  // A degenerate triangle (three collinear points) behaves as its segment.
  r = ClosestPointsPointTriangle(Vector3d(0.5, 1, 0), a, Vector3d(0.5, 0, 0), b);
  EXPECT_NEAR(r.distance, 1.0, 1e-15);
}

TEST(ClosestPoints, PointTriangleAgreesWithBruteForceOnRandomCases) {
  std::mt19937 rng(7);
  for (int i = 0; i < 300; ++i) {
    const Vector3d p = RandomPoint(rng), a = RandomPoint(rng), b = RandomPoint(rng), c = RandomPoint(rng);
    const ClosestPoints r = ClosestPointsPointTriangle(p, a, b, c);
    EXPECT_NEAR(r.distance, (r.on_first - r.on_second).norm(), 1e-15);
    // The exact answer is never worse than a sample and within the oracle's resolution of the best one.
    const double oracle = BruteForcePointTriangle(p, a, b, c);
    EXPECT_LE(r.distance, oracle + 1e-12) << "case " << i;
    EXPECT_GE(r.distance, oracle - 1e-6) << "case " << i;
  }
}

TEST(ClosestPoints, SegmentSegmentMatchesAnalyticCases) {
  // Skew perpendicular lines 1 apart, closest at their middles.
  auto r = ClosestPointsSegmentSegment(Vector3d(-1, 0, 0), Vector3d(1, 0, 0), Vector3d(0, -1, 1),
                                       Vector3d(0, 1, 1));
  EXPECT_NEAR(r.distance, 1.0, 1e-15);
  EXPECT_TRUE(r.on_first.isApprox(Vector3d(0, 0, 0), 1e-15));
  EXPECT_TRUE(r.on_second.isApprox(Vector3d(0, 0, 1), 1e-15));
  // Parallel, overlapping: distance 0.5; clamped ends: endpoint to endpoint.
  r = ClosestPointsSegmentSegment(Vector3d(0, 0, 0), Vector3d(2, 0, 0), Vector3d(1, 0.5, 0),
                                  Vector3d(3, 0.5, 0));
  EXPECT_NEAR(r.distance, 0.5, 1e-15);
  r = ClosestPointsSegmentSegment(Vector3d(0, 0, 0), Vector3d(1, 0, 0), Vector3d(2, 1, 0), Vector3d(3, 1, 0));
  EXPECT_NEAR(r.distance, std::sqrt(2.0), 1e-15);
  // Degenerate segments: point to point, point to segment.
  r = ClosestPointsSegmentSegment(Vector3d(0, 0, 0), Vector3d(0, 0, 0), Vector3d(0, 3, 4), Vector3d(0, 3, 4));
  EXPECT_NEAR(r.distance, 5.0, 1e-15);
  r = ClosestPointsSegmentSegment(Vector3d(0.5, 2, 0), Vector3d(0.5, 2, 0), Vector3d(0, 0, 0),
                                  Vector3d(1, 0, 0));
  EXPECT_NEAR(r.distance, 2.0, 1e-15);
}

TEST(ClosestPoints, SegmentSegmentAgreesWithGoldenSectionOnRandomCases) {
  std::mt19937 rng(11);
  for (int i = 0; i < 500; ++i) {
    const Vector3d p0 = RandomPoint(rng), p1 = RandomPoint(rng), q0 = RandomPoint(rng), q1 = RandomPoint(rng);
    const ClosestPoints r = ClosestPointsSegmentSegment(p0, p1, q0, q1);
    // The distance from p(s) to segment q is convex in s.
    const double oracle = MinimizeConvex([&](double s) {
      const Vector3d p = p0 + s * (p1 - p0);
      const Vector3d d = q1 - q0;
      const double t = std::clamp((p - q0).dot(d) / d.squaredNorm(), 0.0, 1.0);
      return (p - q0 - t * d).norm();
    });
    EXPECT_NEAR(r.distance, oracle, 1e-9) << "case " << i;
    EXPECT_NEAR(r.distance, (r.on_first - r.on_second).norm(), 1e-15);
  }
}

TEST(ClosestPoints, SegmentTriangleHandlesPiercingParallelAndEdgeCases) {
  const Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  // Piercing the face: 0 at the piercing point.
  auto r = ClosestPointsSegmentTriangle(Vector3d(0.25, 0.25, -1), Vector3d(0.25, 0.25, 1), a, b, c);
  EXPECT_EQ(r.distance, 0.0);
  EXPECT_TRUE(r.on_first.isApprox(Vector3d(0.25, 0.25, 0), 1e-15));
  // Passing beside the hypotenuse without piercing: the edge–segment distance.
  r = ClosestPointsSegmentTriangle(Vector3d(1, 1, -1), Vector3d(1, 1, 1), a, b, c);
  EXPECT_NEAR(r.distance, std::sqrt(0.5), 1e-15);
  // Parallel to the face above it, partly over it: its height.
  r = ClosestPointsSegmentTriangle(Vector3d(-1, 0.2, 0.3), Vector3d(3, 0.2, 0.3), a, b, c);
  EXPECT_NEAR(r.distance, 0.3, 1e-15);
  // In the plane, crossing the triangle: touching (0).
  r = ClosestPointsSegmentTriangle(Vector3d(-1, 0.2, 0), Vector3d(3, 0.2, 0), a, b, c);
  EXPECT_NEAR(r.distance, 0.0, 1e-15);
  // In the plane, outside it.
  r = ClosestPointsSegmentTriangle(Vector3d(-1, -0.5, 0), Vector3d(3, -0.5, 0), a, b, c);
  EXPECT_NEAR(r.distance, 0.5, 1e-15);
}

TEST(ClosestPoints, SegmentTriangleAgreesWithGoldenSectionOnRandomCases) {
  std::mt19937 rng(3);
  int piercing = 0;
  for (int i = 0; i < 1000; ++i) {
    const Vector3d p0 = RandomPoint(rng), p1 = RandomPoint(rng);
    const Vector3d a = RandomPoint(rng), b = RandomPoint(rng), c = RandomPoint(rng);
    const ClosestPoints r = ClosestPointsSegmentTriangle(p0, p1, a, b, c);
    const double oracle = GoldenSegmentTriangle(p0, p1, a, b, c);
    EXPECT_NEAR(r.distance, oracle, 1e-9) << "case " << i;
    EXPECT_NEAR(r.distance, (r.on_first - r.on_second).norm(), 1e-12);
    // Each point lies on its own set.
    EXPECT_NEAR(ClosestPointsPointTriangle(r.on_second, a, b, c).distance, 0.0, 1e-12);
    EXPECT_NEAR(ClosestPointsSegmentSegment(r.on_first, r.on_first, p0, p1).distance, 0.0, 1e-12);
    piercing += r.distance == 0.0;
  }
  EXPECT_GT(piercing, 50);  // the random cases include many piercing segments
}

}  // namespace
}  // namespace vhgrasp
