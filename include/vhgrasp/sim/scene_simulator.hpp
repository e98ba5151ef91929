#pragma once
/// \file
/// One simulated scene: an object placed on a table and a depth frame from a head camera, with its ground
/// truth, the simulated touch (S2) on the true surface, and the measure of an estimate against the truth.
/// Perception, touches and fitting run in pipeline::Pipeline (pipeline/simulation.hpp wires them up).

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/core/timer.hpp"
#include "vhgrasp/sim/depth_camera.hpp"
#include "vhgrasp/sim/object_library.hpp"
#include "vhgrasp/sim/table_scene.hpp"
#include "vhgrasp/sim/touch_simulator.hpp"

namespace vhgrasp::sim {

/// How good an estimate was after a number of touches.
struct EstimateError {
  int touches = 0;
  /// Mean distance from the true surface's unseen side (its normal facing away from the camera, above the
  /// table) to the estimated surface [m], and the same over the whole true surface above the table.
  double unseen_mean_m = 0.0;
  double all_mean_m = 0.0;
  /// The estimate's enclosed volume over the true object's (the true mesh's divergence-theorem volume;
  /// approximate for a scan with holes).
  double volume_ratio = 0.0;
};

struct SimulatedScene {
  std::string object_name;
  PlacedObject placed;                                     ///< the object in the table frame S
  Eigen::Isometry3d T_SC = Eigen::Isometry3d::Identity();  ///< the camera in S
  DepthFrame frame;                                        ///< the cloud in C (what a robot would see)
  TriangleMesh truth_C;                                    ///< the placed, scaled true surface in C
  /// The table plane in C, (n, d) with n up (toward the camera's side) and n·p + d = 0.
  Eigen::Vector4d table_C = Eigen::Vector4d::Zero();
  Timings timings;  ///< "place", "render" [ms]

  /// p_C = T_C_object · (scale · p_mesh): the ground truth of design §6.
  Eigen::Isometry3d T_C_object() const;
  std::string Report() const;
};

/// Runs a scene from a seed: TableScene places the object, CameraPlacement picks the camera, DepthCamera
/// renders object and table. Deterministic for a seed, whatever the thread count. Const and thread-safe.
class SceneSimulator {
 public:
  struct Options {
    TableScene::Options table;
    CameraPlacement camera_placement;
    DepthCamera::Options camera;
    /// The table top's size (a rectangle centred under the object) [m].
    double table_size_x_m = 1.2;
    double table_size_y_m = 0.8;
    void Validate() const;
  };

  SceneSimulator();
  explicit SceneSimulator(Options options);
  const Options& options() const { return options_; }

  /// Throws what placing and rendering throw (InvalidArgument for a mesh without faces). pool: renders the
  /// frame (none: the calling thread); the scene does not depend on it.
  SimulatedScene Run(const SimObject& object, std::uint64_t seed, const ThreadPool* pool = nullptr) const;

 private:
  Options options_;
};

/// The simulated touch on a scene: a TouchSimulator on the true surface in C, the true table blocking the
/// fingertip. The scene must outlive it.
TouchSimulator SceneTouchSimulator(const SimulatedScene& scene, TouchSimulator::Options options);

/// Measures estimates of one scene against its truth: samples the true surface once (seeded), keeps what
/// lies above the table, and splits off the side the camera faces away from. Immutable; Measure is
/// thread-safe.
class EstimateErrorMeter {
 public:
  EstimateErrorMeter(const SimulatedScene& scene, int samples, std::uint64_t seed);
  /// mesh_W: an estimated surface in S1's scene frame W, T_CW: that frame in C.
  EstimateError Measure(int touches, const TriangleMesh& mesh_W, const Eigen::Isometry3d& T_CW) const;

 private:
  Eigen::Matrix3Xd unseen_C_, all_C_;
  double true_volume_m3_ = 0.0;
};

}  // namespace vhgrasp::sim
