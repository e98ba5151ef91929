#pragma once
/// \file
/// A simulated structured-light depth camera (PrimeSense / Kinect v1 class): ray casting against meshes with
/// Embree, depth noise that grows with distance, disparity quantization and dropout at grazing angles.

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "vhgrasp/core/point_cloud.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/core/triangle_mesh.hpp"
#include "vhgrasp/sim/camera.hpp"

namespace vhgrasp::sim {

/// Depth noise models.
enum class DepthNoiseModel {
  kNone,        ///< exact depths (quantization and dropout still apply when enabled)
  kNguyen2012,  ///< Nguyen, Izadi & Lovell, "Modeling Kinect Sensor Noise for Improved 3D Reconstruction
                ///< and Tracking", 3DIMPVT 2012: axial σ_z = 1.2 mm + 1.9 mm/m² · (z − 0.4 m)², plus
                ///< 0.1 mm · θ²/(√z (π/2 − θ)²) beyond θ = 60° incidence; lateral σ_L = 0.8 px + 0.035 px ·
                ///< θ/(π/2 − θ)
};
std::string_view ToString(DepthNoiseModel model);
/// Parses "none" or "nguyen2012"; throws InvalidArgument otherwise.
DepthNoiseModel ParseDepthNoiseModel(std::string_view text);

/// One rendered frame.
struct DepthFrame {
  /// The returns in the camera's optical frame C (x right, y down, z forward), sensor pose identity (the PCD
  /// VIEWPOINT), row-major pixel order.
  PointCloud cloud_C;
  /// Which mesh each point hit (index into the meshes passed to Render).
  std::vector<int> mesh_index;
  /// height × width depth image along the optical axis [m]; 0 where there is no return.
  Eigen::MatrixXf depth_m;
  std::size_t dropped_grazing = 0;  ///< hits dropped for a grazing incidence
  std::size_t out_of_range = 0;     ///< hits nearer than min_range_m or beyond max_range_m
  double render_ms = 0.0;
};

/// Renders depth frames of triangle meshes (Embree 3 ray casting, one ray per pixel centre). Noise is drawn
/// from the seed per image row, so a frame is the same bit for bit for any thread count. Const and
/// thread-safe; each Render builds its own Embree scene.
class DepthCamera {
 public:
  struct Options {
    PinholeCamera camera;  ///< 640 × 480, f = 525 px, 0.4–3 m
    DepthNoiseModel noise = DepthNoiseModel::kNguyen2012;
    /// Quantize depth the way the sensor's disparity is: d = f·b/z rounded to disparity_step_px
    /// (Khoshelham & Elberink, "Accuracy and Resolution of Kinect Depth Data", Sensors 2012: the step grows
    /// with z², about 3 mm at 1 m).
    bool quantize = true;
    double baseline_m = 0.075;         ///< projector–camera baseline
    double disparity_step_px = 0.125;  ///< 1/8 px sub-pixel disparity
    /// Returns whose incidence angle (between the ray and the surface normal) exceeds this are dropped, as
    /// the projected pattern is lost at grazing angles [deg]; ≥ 90 disables.
    double grazing_dropout_deg = 80.0;

    void Validate() const;
  };

  DepthCamera();
  explicit DepthCamera(Options options);
  const Options& options() const { return options_; }

  /// Renders meshes_W (any frame W) seen from the camera at T_WC (optical frame: z forward, y down).
  /// Throws InvalidArgument for a mesh with bad indices or non-finite vertices, Error when Embree fails.
  /// pool: casts the rows' rays (none: the calling thread); the frame does not depend on it.
  DepthFrame Render(const std::vector<TriangleMesh>& meshes_W, const Eigen::Isometry3d& T_WC,
                    std::uint64_t seed, const ThreadPool* pool = nullptr) const;

  /// Axial noise standard deviation of the model at depth z [m] and incidence angle θ [rad].
  double AxialSigma(double depth_m, double incidence_rad) const;
  /// Lateral noise standard deviation [px] at incidence angle θ [rad].
  double LateralSigmaPx(double incidence_rad) const;
  /// The depth the sensor reports for a true depth (disparity quantization when enabled).
  double Quantize(double depth_m) const;

 private:
  Options options_;
};

/// Where a humanoid's head camera looks from: in front of and above the object, at a distance and
/// elevation drawn uniformly from ranges (fixed when min = max), looking at a target point.
struct CameraPlacement {
  /// The farthest camera a scene takes [m]: beyond any depth sensor's range (a farther one rendered nothing,
  /// and 1e308 overflowed the ray tracer).
  static constexpr double kMaxDistanceM = 100.0;
  double distance_min_m = 0.8;  ///< from the camera to the target
  double distance_max_m = 1.1;
  double elevation_min_deg = 30.0;  ///< of the line of sight above the table plane
  double elevation_max_deg = 50.0;
  /// Azimuth of the camera around the target, measured from −x of S, uniform in ±azimuth_range_deg.
  double azimuth_range_deg = 0.0;

  void Validate() const;
  /// The camera pose T_SC looking at target_S (table frame S, z up), from rng.
  Eigen::Isometry3d Sample(const Eigen::Vector3d& target_S, Rng& rng) const;
};

/// A table top as a mesh: a rectangle at z = 0 of S, centred on the origin, size_x × size_y [m], facing up.
TriangleMesh TableTopMesh(double size_x_m, double size_y_m);

}  // namespace vhgrasp::sim
