#pragma once
/// \file
/// The pinhole model of the simulated depth cameras and where such a camera looks from.

#include <Eigen/Geometry>

namespace vhgrasp::sim {

/// Pinhole intrinsics, PrimeSense-like defaults.
struct PinholeCamera {
  /// The largest image side Validate accepts: a depth image is width × height floats and a ray per pixel, so
  /// 8192 × 8192 is 256 MiB and minutes of ray casting. Raise it here for a bigger simulated sensor.
  static constexpr int kMaxSidePx = 8192;

  int width = 640;
  int height = 480;
  double fx = 525.0;  ///< focal lengths [px]
  double fy = 525.0;
  double cx = 319.5;  ///< principal point [px]
  double cy = 239.5;
  double min_range_m = 0.4;  ///< no return closer than this (along the optical axis)
  double max_range_m = 3.0;  ///< no return farther than this

  /// Throws InvalidArgument naming the field when a value is out of range: sides in [1, kMaxSidePx], finite
  /// focal lengths > 0, the principal point inside the image, 0 <= min_range_m < max_range_m (finite).
  void Validate() const;
};

/// The camera's pose when it sits at position_W and looks at target_W with world z up: optical z forward,
/// x to the right, y down. Throws InvalidArgument when the view direction is vertical or zero.
Eigen::Isometry3d LookAt(const Eigen::Vector3d& position_W, const Eigen::Vector3d& target_W);

}  // namespace vhgrasp::sim
