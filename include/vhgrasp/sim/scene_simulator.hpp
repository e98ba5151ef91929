#pragma once
/// \file
/// One simulated scene, end to end: an object placed on a table, a depth frame from a head camera, S1
/// segmentation, the S3 fit and k simulated S2 touches. What vhgrasp-sim runs and what dataset generation
/// repeats.

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "vhgrasp/core/contact.hpp"
#include "vhgrasp/core/timer.hpp"
#include "vhgrasp/exploration/touch_explorer.hpp"
#include "vhgrasp/perception/segmenter.hpp"
#include "vhgrasp/sim/depth_camera.hpp"
#include "vhgrasp/sim/object_library.hpp"
#include "vhgrasp/sim/table_scene.hpp"
#include "vhgrasp/sim/touch_simulator.hpp"

namespace vhgrasp::sim {

/// How good the estimate was after a number of touches.
struct EstimateError {
  int touches = 0;
  /// Mean distance from the true surface's unseen side (its normal facing away from the camera, above the
  /// table) to the estimated surface [m], and the same over the whole true surface above the table.
  double unseen_mean_m = 0.0;
  double all_mean_m = 0.0;
};

struct SimulatedScene {
  std::string object_name;
  PlacedObject placed;                                      ///< the object in the table frame S
  Eigen::Isometry3d T_S_C = Eigen::Isometry3d::Identity();  ///< the camera in S
  DepthFrame frame;                                         ///< the cloud in C (what a robot would see)
  perception::SegmentedScene segmented;                     ///< S1 (frame W)
  exploration::ExplorationResult exploration;               ///< S2 + S3 (frame W)
  std::vector<TouchOutcome> touch_outcomes;  ///< one per exploration attempt, in order (frame W)
  std::vector<Contact> contacts_C;           ///< the touches in C (true normals if kept)
  std::vector<EstimateError> errors;         ///< after 0, 1, … touches (if measured)
  Timings timings;  ///< "place", "render", "S1", "S2_S3", "error" (measuring EstimateError) [ms]

  /// p_C = T_C_object · (scale · p_mesh): the ground truth of design §6.
  Eigen::Isometry3d T_C_object() const;
  std::string Report() const;
};

/// Runs a scene from a seed: TableScene places the object, CameraPlacement picks the camera, DepthCamera
/// renders object and table, perception::Segmenter runs S1 on the cloud, and TouchExplorer makes k touches
/// with a TouchSimulator on the true mesh (the true table blocks the fingertip). Deterministic for a seed,
/// whatever the thread count. Const and thread-safe.
class SceneSimulator {
 public:
  struct Options {
    TableScene::Options table;
    CameraPlacement camera_placement;
    DepthCamera::Options camera;
    /// The table top's size (a rectangle centred under the object) [m].
    double table_size_x_m = 1.2;
    double table_size_y_m = 0.8;
    perception::Segmenter::Options segmenter;
    exploration::TouchExplorer::Options exploration;
    TouchSimulator::Options touch;
    /// Contacts keep their true normals in contacts_C and the CSV (the GP uses them only with
    /// exploration.use_contact_normals).
    bool keep_true_normals = false;
    /// Measure EstimateError after every fit from this many true-surface samples (0: do not measure).
    int error_samples = 2000;
    /// Threads for rendering, fitting and meshing (0: hardware concurrency); results do not depend on it.
    int threads = 0;

    void Validate() const;
  };

  SceneSimulator();
  explicit SceneSimulator(Options options);
  const Options& options() const { return options_; }

  /// Throws NotFoundError when S1 finds no object in the rendered cloud (the camera missed it), and what the
  /// stages throw.
  SimulatedScene Run(const SimObject& object, std::uint64_t seed) const;

 private:
  Options options_;
};

}  // namespace vhgrasp::sim
