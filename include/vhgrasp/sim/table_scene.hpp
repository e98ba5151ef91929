#pragma once
/// \file
/// An object resting on a table: a seeded stable pose found by dropping it with Bullet and letting it settle.

#include <Eigen/Geometry>
#include <cstdint>
#include <string>

#include "vhgrasp/core/triangle_mesh.hpp"

namespace vhgrasp::sim {

/// Where the object ended up. Frame S is the simulation's world: the table top is the plane z = 0 (z up),
/// and the object's volume centroid lies above the origin.
struct PlacedObject {
  Eigen::Isometry3d T_S_object = Eigen::Isometry3d::Identity();  ///< p_S = T_S_object · (scale · p_mesh)
  double scale = 1.0;                                            ///< applied to the mesh before the pose
  TriangleMesh mesh_S;         ///< the scaled mesh at its resting pose; its lowest vertex at z = 0
  double settle_time_s = 0.0;  ///< simulated time until at rest
  bool settled = false;        ///< came to rest within Options::max_settle_s (else: the last pose is kept)
  std::string Report() const;
};

/// Places an object on a table (Ottenhaus et al. 2019, §IV: objects randomly rotated and scaled). From the
/// seed: a uniform scale in [scale_min, scale_max], a uniform random orientation, a drop from drop_height_m
/// onto the table with Bullet (the object's convex hull, its mass at the volume centroid) until it rests,
/// then a uniform rotation about the vertical. The lowest vertex is then put exactly on the table (Bullet
/// keeps a collision margin) and the centroid over the origin. Deterministic: same mesh and seed, same pose,
/// bit for bit. Const and thread-safe (every call builds its own Bullet world).
class TableScene {
 public:
  /// The largest side of a placed (scaled) object Place accepts [m]: a mesh in millimetres read as metres, or
  /// a runaway scale, is refused rather than rendered as a scene the camera cannot see.
  static constexpr double kMaxObjectSideM = 2.0;

  struct Options {
    /// Uniform scale range applied to the mesh, > 0.
    double scale_min = 1.0;
    double scale_max = 1.0;
    /// Height of the object's lowest point above the table when released [m].
    double drop_height_m = 0.01;
    /// Simulation step [s] and the longest settling time simulated [s].
    double time_step_s = 1.0 / 240.0;
    double max_settle_s = 6.0;
    /// At rest: linear speed below rest_speed_mps and angular speed below rest_angular_speed_radps for
    /// rest_duration_s in a row.
    double rest_speed_mps = 0.002;
    double rest_angular_speed_radps = 0.02;
    double rest_duration_s = 0.2;
    /// Coulomb friction of object and table (Bullet's combined coefficient is their product).
    double friction = 0.8;
    /// Rotate about the vertical by a uniform random angle after settling.
    bool random_yaw = true;

    void Validate() const;
  };

  TableScene();
  explicit TableScene(Options options);
  const Options& options() const { return options_; }

  /// Places mesh (in its own frame, metres) on the table. Throws InvalidArgument for a mesh without faces or
  /// with non-finite vertices, whose convex hull is flat, or that is over kMaxObjectSideM across once scaled.
  PlacedObject Place(const TriangleMesh& mesh, std::uint64_t seed) const;

 private:
  Options options_;
};

}  // namespace vhgrasp::sim
