#pragma once
/// \file
/// Surface normals of a point cloud, oriented toward the sensor (so visible surfaces get outward normals).

#include <Eigen/Core>

#include "vhgrasp/core/point_cloud.hpp"

namespace vhgrasp::perception {

/// PCA normals of each point's `neighbors` nearest neighbours (PCL), flipped to face viewpoint. A column is
/// NaN where no normal could be estimated. Throws InvalidArgument when neighbors < 3.
Eigen::Matrix3Xf EstimateNormals(const Eigen::Matrix3Xf& points, int neighbors,
                                 const Eigen::Vector3f& viewpoint);

/// The cloud with estimated normals facing its sensor origin; points without a normal are dropped.
PointCloud WithEstimatedNormals(const PointCloud& cloud, int neighbors = 30);

}  // namespace vhgrasp::perception
