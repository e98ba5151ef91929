#pragma once
/// \file
/// Farthest-point sampling: an even subset of a point set (S1's reduced observations and free-space
/// candidates, the GPIS's free-space rows, the tools' --reduced_points).

#include <Eigen/Core>
#include <vector>

namespace vhgrasp {

/// Up to count indices of points, each the point farthest from those already chosen, starting with the point
/// farthest from the centroid. Deterministic; spreads evenly over the cloud.
std::vector<int> FarthestPointSample(const Eigen::Matrix3Xf& points, int count);

}  // namespace vhgrasp
