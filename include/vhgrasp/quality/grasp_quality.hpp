#pragma once
/// \file
/// Ground-truth quality of a grasp on a known mesh: close the hand, test force closure, and P_G — the
/// fraction of perturbed grasps that still reach force closure (design §5 "Grasp quality"; success: P_G ≥
/// 0.8).

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>

#include "vhgrasp/hand/closer.hpp"
#include "vhgrasp/quality/force_closure.hpp"

namespace vhgrasp::quality {

struct GraspQuality {
  hand::ClosingResult closing;  ///< the nominal closing
  bool force_closure = false;   ///< of the nominal grasp (hull test)
  double epsilon = 0.0;         ///< of the nominal grasp
  double p_g = 0.0;             ///< fraction of perturbed grasps in force closure
  int samples = 0;              ///< perturbed grasps tried
  int closed = 0;               ///< of which in force closure
  int retreated = 0;            ///< perturbed grasps that started in collision and were backed off until free
  int failed_in_collision = 0;  ///< still in collision after the largest retreat (counted as failures)
};

/// Evaluates grasps of one hand on one object. Const and thread-safe.
class GraspEvaluator {
 public:
  struct Options {
    int perturbations = 30;          ///< N
    double position_range_m = 0.01;  ///< ± per axis
    double rotation_range_rad =
        0.0872664626;             ///< ± 5° per axis (rotation vector), about the contacts' centroid
    double max_retreat_m = 0.03;  ///< back-off along the approach for a perturbed start in collision
    double retreat_step_m = 0.002;
    std::uint64_t seed = 1;
    int threads = 0;  ///< 0: all cores; the result does not depend on it
    hand::Closer::Options closer;
    void Validate() const;
  };

  /// centre: the object's volume centroid o; lambda: the torque scale (TorqueScale of the mesh about o).
  GraspEvaluator(const hand::HandModel& hand, const hand::CollisionMesh& object,
                 const Eigen::Vector3d& centre, double lambda, Options options);

  /// T_object_tcp: the grasp's TCP frame in the object's frame. obstacle_plane as in Closer::Close.
  GraspQuality Evaluate(const Eigen::Isometry3d& T_object_tcp,
                        const std::optional<Eigen::Vector4d>& obstacle_plane = std::nullopt) const;

 private:
  const hand::HandModel& hand_;
  const hand::CollisionMesh& object_;
  Eigen::Vector3d centre_;
  double lambda_;
  Options options_;
  hand::Closer closer_;
};

}  // namespace vhgrasp::quality
