#pragma once
/// \file
/// Closest points between points, segments and triangles in 3-D (Ericson, Real-Time Collision Detection,
/// 2005, §5.1.5 and §5.1.9), exact in double precision: the leaf test of hand–mesh distance queries.

#include <Eigen/Core>

namespace vhgrasp {

/// The nearest pair of points of two sets and their distance.
struct ClosestPoints {
  Eigen::Vector3d on_first = Eigen::Vector3d::Zero();
  Eigen::Vector3d on_second = Eigen::Vector3d::Zero();
  double distance = 0.0;  ///< |on_first − on_second|; 0 when the sets intersect
};

/// Point p and the triangle (a, b, c); degenerate triangles (segments, points) are handled.
ClosestPoints ClosestPointsPointTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                         const Eigen::Vector3d& b, const Eigen::Vector3d& c);

/// Segments p0–p1 and q0–q1; either may be a point.
ClosestPoints ClosestPointsSegmentSegment(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                          const Eigen::Vector3d& q0, const Eigen::Vector3d& q1);

/// Segment p0–p1 and the triangle (a, b, c). A segment piercing the triangle gives distance 0 at the
/// piercing point; otherwise the nearest pair involves an endpoint of the segment or an edge of the triangle,
/// and the minimum over those five cases is exact.
ClosestPoints ClosestPointsSegmentTriangle(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                           const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                           const Eigen::Vector3d& c);

}  // namespace vhgrasp
