#pragma once
/// \file
/// PointCloud: points with optional outward normals, colours and per-point source tags (design §4).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string_view>
#include <vector>

namespace vhgrasp {

/// Where a point was observed.
enum class PointSource : std::uint8_t { kVisual, kTactile };

std::string_view ToString(PointSource source);
/// Parses "visual" or "tactile"; throws InvalidArgument otherwise.
PointSource ParsePointSource(std::string_view text);

/// A set of 3-D points in one frame, in metres. Optional attributes are either empty or have one column
/// (entry) per point. Normals are the object's outward unit surface normals (design §2).
struct PointCloud {
  Eigen::Matrix3Xf points;                                ///< 3 × N positions [m]
  Eigen::Matrix3Xf normals;                               ///< 3 × N outward unit normals, or empty
  Eigen::Matrix<std::uint8_t, 3, Eigen::Dynamic> colors;  ///< 3 × N RGB, or empty
  std::vector<PointSource> sources;                       ///< N tags, or empty (all visual)
  /// Sensor pose in the cloud's frame (the PCD VIEWPOINT): origin [m] and orientation.
  Eigen::Vector3f sensor_origin = Eigen::Vector3f::Zero();
  Eigen::Quaternionf sensor_orientation = Eigen::Quaternionf::Identity();

  Eigen::Index size() const { return points.cols(); }
  bool empty() const { return points.cols() == 0; }
  bool has_normals() const { return normals.cols() != 0; }
  bool has_colors() const { return colors.cols() != 0; }
  bool has_sources() const { return !sources.empty(); }

  /// Throws InvalidArgument when an optional attribute has a size other than 0 or size().
  void Validate() const;
  /// The cloud restricted to the given point indices, attributes and sensor pose kept.
  PointCloud Select(const std::vector<int>& indices) const;
};

/// Returns T · cloud: points transformed, normals rotated, sensor pose moved along.
PointCloud Transformed(const PointCloud& cloud, const Eigen::Isometry3d& T);

}  // namespace vhgrasp
