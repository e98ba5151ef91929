#include "vhgrasp/core/closest_points.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace vhgrasp {
namespace {

ClosestPoints Pair(const Eigen::Vector3d& first, const Eigen::Vector3d& second) {
  return {first, second, (first - second).norm()};
}

/// The point of segment a–b nearest to p (a point when a == b).
Eigen::Vector3d ClosestOnSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                 const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (!(len2 > 0.0)) return a;
  return a + std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) * ab;
}

}  // namespace

ClosestPoints ClosestPointsPointTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                         const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  // Voronoi regions of the vertices, then of the edges, else the face (Ericson §5.1.5).
  const Eigen::Vector3d ab = b - a;
  const Eigen::Vector3d ac = c - a;
  const Eigen::Vector3d ap = p - a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return Pair(p, a);
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return Pair(p, b);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return Pair(p, a + d1 / (d1 - d3) * ab);
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return Pair(p, c);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return Pair(p, a + d2 / (d2 - d6) * ac);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    return Pair(p, b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b));
  }
  const double sum = va + vb + vc;
  if (!(sum > 0.0)) {
    // A degenerate (zero-area) triangle whose regions did not decide: the nearest of its three edges.
    ClosestPoints best = Pair(p, ClosestOnSegment(p, a, b));
    for (const ClosestPoints& e : {Pair(p, ClosestOnSegment(p, b, c)), Pair(p, ClosestOnSegment(p, c, a))})
      if (e.distance < best.distance) best = e;
    return best;
  }
  return Pair(p, a + (vb / sum) * ab + (vc / sum) * ac);
}

ClosestPoints ClosestPointsSegmentSegment(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                          const Eigen::Vector3d& q0, const Eigen::Vector3d& q1) {
  // Ericson §5.1.9: minimize |p0 + s d1 − q0 − t d2| over s, t in [0, 1].
  const Eigen::Vector3d d1 = p1 - p0;
  const Eigen::Vector3d d2 = q1 - q0;
  const Eigen::Vector3d r = p0 - q0;
  const double a = d1.squaredNorm();
  const double e = d2.squaredNorm();
  const double f = d2.dot(r);
  double s = 0.0;
  double t = 0.0;
  if (!(a > 0.0) && !(e > 0.0)) return Pair(p0, q0);
  if (!(a > 0.0)) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (!(e > 0.0)) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;  // ≥ 0; 0 when parallel
      s = denom > 1e-14 * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return Pair(p0 + s * d1, q0 + t * d2);
}

ClosestPoints ClosestPointsSegmentTriangle(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                           const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                           const Eigen::Vector3d& c) {
  // Does the segment pierce the triangle? Signed heights of the endpoints over its plane, then the crossing
  // point's barycentric signs.
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double h0 = n.dot(p0 - a);
  const double h1 = n.dot(p1 - a);
  if ((h0 <= 0.0 && h1 >= 0.0) || (h0 >= 0.0 && h1 <= 0.0)) {
    if (h0 != h1) {
      const Eigen::Vector3d x = p0 + (h0 / (h0 - h1)) * (p1 - p0);
      const double u = n.dot((b - a).cross(x - a));
      const double v = n.dot((c - b).cross(x - b));
      const double w = n.dot((a - c).cross(x - c));
      if (u >= 0.0 && v >= 0.0 && w >= 0.0) return {x, x, 0.0};
    }
    // In the plane (h0 == h1 == 0) a touching segment crosses an edge or has an endpoint inside: the cases
    // below find it at distance 0.
  }
  ClosestPoints best = ClosestPointsPointTriangle(p0, a, b, c);
  const auto consider = [&best](const ClosestPoints& candidate) {
    if (candidate.distance < best.distance) best = candidate;
  };
  consider(ClosestPointsPointTriangle(p1, a, b, c));
  consider(ClosestPointsSegmentSegment(p0, p1, a, b));
  consider(ClosestPointsSegmentSegment(p0, p1, b, c));
  consider(ClosestPointsSegmentSegment(p0, p1, c, a));
  return best;
}

}  // namespace vhgrasp
