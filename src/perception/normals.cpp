#include "vhgrasp/perception/normals.hpp"

#include <pcl/features/normal_3d.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp::perception {

Eigen::Matrix3Xf EstimateNormals(const Eigen::Matrix3Xf& points, int neighbors,
                                 const Eigen::Vector3f& viewpoint) {
  if (neighbors < 3) {
    throw InvalidArgument("EstimateNormals: neighbors = " + std::to_string(neighbors) + "; must be >= 3");
  }
  Eigen::Matrix3Xf normals =
      Eigen::Matrix3Xf::Constant(3, points.cols(), std::numeric_limits<float>::quiet_NaN());
  if (points.cols() < 3) return normals;
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->resize(static_cast<std::size_t>(points.cols()));
  for (Eigen::Index i = 0; i < points.cols(); ++i)
    (*cloud)[static_cast<std::size_t>(i)].getVector3fMap() = points.col(i);
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setInputCloud(cloud);
  ne.setSearchMethod(std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
  ne.setKSearch(std::min<int>(neighbors, static_cast<int>(cloud->size())));
  pcl::PointCloud<pcl::Normal> estimated;
  ne.compute(estimated);
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    Eigen::Vector3f n = estimated[static_cast<std::size_t>(i)].getNormalVector3fMap();
    if (!n.allFinite() || n.norm() < 0.5F) continue;
    n.normalize();
    if (n.dot(viewpoint - points.col(i)) < 0.0F) n = -n;
    normals.col(i) = n;
  }
  return normals;
}

PointCloud WithEstimatedNormals(const PointCloud& cloud, int neighbors) {
  cloud.Validate();
  const Eigen::Matrix3Xf normals = EstimateNormals(cloud.points, neighbors, cloud.sensor_origin);
  std::vector<int> valid;
  for (Eigen::Index i = 0; i < normals.cols(); ++i) {
    if (normals.col(i).allFinite()) valid.push_back(static_cast<int>(i));
  }
  PointCloud out = cloud.Select(valid);
  out.normals.resize(3, static_cast<Eigen::Index>(valid.size()));
  for (std::size_t k = 0; k < valid.size(); ++k)
    out.normals.col(static_cast<Eigen::Index>(k)) = normals.col(valid[k]);
  return out;
}

}  // namespace vhgrasp::perception
