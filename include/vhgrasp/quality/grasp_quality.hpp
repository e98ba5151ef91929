#pragma once
/// \file
/// Ground-truth quality of a grasp on a known mesh: close the hand, test force closure, and P_G — the
/// fraction of perturbed grasps that still reach force closure (design §5 "Grasp quality"; success: P_G ≥
/// 0.8).

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>

#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/hand/closer.hpp"
#include "vhgrasp/quality/execution.hpp"
#include "vhgrasp/quality/force_closure.hpp"

namespace vhgrasp::quality {

struct GraspQuality {
  hand::ClosingResult closing;                  ///< the nominal execution's closing
  StopReason stop = StopReason::kStartBlocked;  ///< why the nominal guarded move stopped
  double approach_distance_m = 0.0;             ///< how far its TCP travelled from the free start
  bool force_closure = false;   ///< of the nominal grasp (hull test; false without nominal_hull)
  double epsilon = 0.0;         ///< of the nominal grasp (0 without nominal_hull)
  double p_g = 0.0;             ///< fraction of perturbed grasps in force closure
  int samples = 0;              ///< perturbed grasps tried
  int closed = 0;               ///< of which in force closure
  int failed_in_collision = 0;  ///< perturbed grasps with no free start within max_start_m (failures)
  int stopped_by_table = 0;     ///< perturbed guarded moves the table stopped before the object
  int overshot = 0;             ///< perturbed guarded moves that touched nothing
};

/// Evaluates grasps of one hand on one object (the ground truth, design §5): each grasp is executed
/// (GraspExecutor: free start behind G, guarded move, close) and tested for force closure; P_G is the
/// fraction of `perturbations` executions from G moved by a seeded perturbation of its position (±
/// position_range_m per axis, clamped normal σ = range/3; the paper perturbs the position only) and, when
/// rotation_range_deg > 0, of its orientation about the contacts' centroid. Const and thread-safe.
class GraspEvaluator {
 public:
  struct Options {
    int perturbations = 30;           ///< N, in [1, 10000]
    double position_range_m = 0.01;   ///< ± per axis
    double rotation_range_deg = 0.0;  ///< ± per axis (rotation vector); 0: position only, as in the paper
    std::string preshape = "open";    ///< the preshape every execution closes from
    std::uint64_t seed = 1;
    /// The nominal grasp's force closure and ε by its 6-D wrench hull (qhull). P_G does not use them — each
    /// perturbed execution gets the linear-program test — and on a five-finger closing the hull is about
    /// half of the evaluation's time: a labeller that needs P_G alone turns it off (vhgrasp-eval does).
    bool nominal_hull = true;
    GraspExecutor::Options execution;
    void Validate() const;
  };

  /// centre: the object's volume centroid o; lambda: the torque scale (TorqueScale of the mesh about o).
  GraspEvaluator(const hand::HandModel& hand, const meshing::CollisionMesh& object,
                 const Eigen::Vector3d& centre, double lambda, Options options);

  /// T_object_tcp: the grasp's TCP frame G in the object's frame. table: (n, d) in the object frame, the
  /// hand stays above n·p + d = 0; it stops a guarded move like the object does. pool: runs the
  /// perturbations (none: the calling thread); the result does not depend on it.
  GraspQuality Evaluate(const Eigen::Isometry3d& T_object_tcp,
                        const std::optional<Eigen::Vector4d>& table = std::nullopt,
                        const ThreadPool* pool = nullptr) const;

 private:
  const hand::HandModel& hand_;
  Eigen::Vector3d centre_;
  double lambda_;
  Options options_;
  GraspExecutor executor_;
};

}  // namespace vhgrasp::quality
