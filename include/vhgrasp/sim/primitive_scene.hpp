#pragma once
/// \file
/// A small analytic depth-camera simulator for boxes, cylinders and rectangles: the sample scenes and the
/// known-answer tests of S1. (The mesh-based camera with a sensor noise model is sim::DepthCamera.)

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "vhgrasp/core/point_cloud.hpp"
#include "vhgrasp/sim/camera.hpp"

namespace vhgrasp::sim {

/// A rendered cloud and what produced it.
struct RenderedScene {
  PointCloud cloud_C;  ///< points in the camera's optical frame C (x right, y down, z forward); sensor at 0
  Eigen::Isometry3d T_SC = Eigen::Isometry3d::Identity();  ///< camera pose in the scene's world frame
  std::size_t outliers = 0;  ///< points whose depth was replaced by a spurious value
};

/// A scene of analytic primitives in the simulator's world frame S (z up; the frame the primitives and the
/// camera are placed in, as for sim::SceneSimulator; S1 never sees it, and estimates its own scene frame W
/// from the cloud), seen by a pinhole depth camera.
class PrimitiveScene {
 public:
  struct RenderOptions {
    PinholeCamera camera;
    Eigen::Vector3d camera_position_S = Eigen::Vector3d(-0.8, 0.0, 0.6);  ///< [m]
    Eigen::Vector3d look_at_S = Eigen::Vector3d(0.0, 0.0, 0.05);          ///< [m]
    /// Standard deviation of Gaussian depth noise, constant over range [m] (0: none).
    double depth_noise_m = 0.0;
    /// Fraction of returns whose depth is replaced by a uniform value in [min_range_m, depth + 0.3 m].
    double outlier_fraction = 0.0;
    std::uint64_t seed = 1;

    void Validate() const;
  };

  /// An axis-aligned box in its pose's frame, centred on the pose's origin; size = full side lengths [m].
  void AddBox(const Eigen::Isometry3d& pose_S, const Eigen::Vector3d& size_m);
  /// A closed cylinder along its pose's z axis, centred on the pose's origin [m].
  void AddCylinder(const Eigen::Isometry3d& pose_S, double radius_m, double height_m);
  /// A two-sided rectangle in its pose's xy plane, centred on the pose's origin [m].
  void AddRectangle(const Eigen::Isometry3d& pose_S, double size_x_m, double size_y_m);

  /// Casts one ray per pixel (row-major) and returns the first hits, with noise and outliers from the seed.
  RenderedScene Render(const RenderOptions& options) const;

  /// The first hit of the ray origin + t·direction (t > 0) with any primitive, or a negative t.
  double Intersect(const Eigen::Vector3d& origin_S, const Eigen::Vector3d& direction_S) const;

  /// The sample scene: a 1.6 × 1.2 m table (top at z = 0) on a floor 0.75 m below, a wall behind it, a
  /// 6 × 8 × 12 cm box and a cylinder of radius 3.5 cm and height 11 cm standing on it.
  static PrimitiveScene TableTop();

 private:
  enum class Kind { kBox, kCylinder, kRectangle };
  struct Primitive {
    Kind kind;
    Eigen::Isometry3d pose_S;
    Eigen::Vector3d size_m;  ///< box: sides; cylinder: (radius, radius, height); rectangle: (x, y, 0)
  };
  std::vector<Primitive> primitives_;
};

}  // namespace vhgrasp::sim
