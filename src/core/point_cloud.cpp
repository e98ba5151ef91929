#include "vhgrasp/core/point_cloud.hpp"

#include <string>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp {

std::string_view ToString(PointSource source) {
  switch (source) {
    case PointSource::kVisual:
      return "visual";
    case PointSource::kTactile:
      return "tactile";
  }
  return "unknown";
}

PointSource ParsePointSource(std::string_view text) {
  if (text == "visual") return PointSource::kVisual;
  if (text == "tactile") return PointSource::kTactile;
  throw InvalidArgument("point source '" + std::string(text) + "': expected 'visual' or 'tactile'");
}

void PointCloud::Validate() const {
  const auto check = [this](Eigen::Index n, const char* what) {
    if (n != 0 && n != size()) {
      throw InvalidArgument(std::string("PointCloud::") + what + " has " + std::to_string(n) +
                            " entries; must be 0 or one per point (" + std::to_string(size()) + ")");
    }
  };
  check(normals.cols(), "normals");
  check(colors.cols(), "colors");
  check(static_cast<Eigen::Index>(sources.size()), "sources");
}

PointCloud PointCloud::Select(const std::vector<int>& indices) const {
  PointCloud out;
  const auto n = static_cast<Eigen::Index>(indices.size());
  out.points.resize(3, n);
  if (has_normals()) out.normals.resize(3, n);
  if (has_colors()) out.colors.resize(3, n);
  if (has_sources()) out.sources.resize(indices.size());
  for (Eigen::Index i = 0; i < n; ++i) {
    const int j = indices[static_cast<std::size_t>(i)];
    if (j < 0 || j >= size()) {
      throw InvalidArgument("PointCloud::Select: index " + std::to_string(j) + " outside [0, " +
                            std::to_string(size()) + ")");
    }
    out.points.col(i) = points.col(j);
    if (has_normals()) out.normals.col(i) = normals.col(j);
    if (has_colors()) out.colors.col(i) = colors.col(j);
    if (has_sources()) out.sources[static_cast<std::size_t>(i)] = sources[static_cast<std::size_t>(j)];
  }
  out.sensor_origin = sensor_origin;
  out.sensor_orientation = sensor_orientation;
  return out;
}

PointCloud Transformed(const PointCloud& cloud, const Eigen::Isometry3d& T) {
  PointCloud out = cloud;
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  out.points = (R * cloud.points).colwise() + t;
  if (cloud.has_normals()) out.normals = R * cloud.normals;
  out.sensor_origin = R * cloud.sensor_origin + t;
  out.sensor_orientation = Eigen::Quaternionf(R) * cloud.sensor_orientation;
  return out;
}

}  // namespace vhgrasp
