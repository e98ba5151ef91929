#include "vhgrasp/core/convex_hull_2d.hpp"

#include <algorithm>

namespace vhgrasp {
namespace {

/// Twice the signed area of the triangle (o, a, b): > 0 when o → a → b turns counter-clockwise.
double Cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

}  // namespace

std::vector<Eigen::Vector2d> ConvexHull2D(std::vector<Eigen::Vector2d> points) {
  const auto less = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  };
  std::sort(points.begin(), points.end(), less);
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  std::vector<Eigen::Vector2d> hull(2 * points.size());
  std::size_t k = 0;
  for (const auto& p : points) {  // lower chain
    while (k >= 2 && Cross(hull[k - 2], hull[k - 1], p) <= 0.0) --k;
    hull[k++] = p;
  }
  const std::size_t lower = k + 1;
  for (auto it = points.rbegin() + 1; it != points.rend(); ++it) {  // upper chain
    while (k >= lower && Cross(hull[k - 2], hull[k - 1], *it) <= 0.0) --k;
    hull[k++] = *it;
  }
  hull.resize(k - 1);  // the last point repeats the first
  return hull;
}

bool InsideConvexPolygon(const std::vector<Eigen::Vector2d>& h, const Eigen::Vector2d& p) {
  const std::size_t n = h.size();
  if (n < 3) return false;
  // p must lie in the fan wedge (h0, hi, hi+1) found by bisection, then on the inner side of that edge.
  if (Cross(h[0], h[1], p) < 0.0 || Cross(h[0], h[n - 1], p) > 0.0) return false;
  std::size_t lo = 1;
  std::size_t hi = n - 1;
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    (Cross(h[0], h[mid], p) >= 0.0 ? lo : hi) = mid;
  }
  return Cross(h[lo], h[lo + 1], p) >= 0.0;
}

}  // namespace vhgrasp
