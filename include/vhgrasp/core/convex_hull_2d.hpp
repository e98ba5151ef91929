#pragma once
/// \file
/// Planar convex hulls (Andrew's monotone chain) and point-in-convex-polygon tests.

#include <Eigen/Core>
#include <vector>

namespace vhgrasp {

/// The convex hull of points, counter-clockwise, without collinear or repeated vertices. Fewer than three
/// distinct non-collinear points give the extreme points only (0, 1 or 2 vertices). O(n log n).
std::vector<Eigen::Vector2d> ConvexHull2D(std::vector<Eigen::Vector2d> points);

/// True when p lies inside or on the boundary of a counter-clockwise convex polygon with at least 3 vertices.
/// O(log n).
bool InsideConvexPolygon(const std::vector<Eigen::Vector2d>& ccw_hull, const Eigen::Vector2d& p);

}  // namespace vhgrasp
