#pragma once
/// \file
/// S4 skeleton planner (Vahrenkamp et al., "Planning High-Quality Grasps using Mean Curvature Object
/// Skeletons", RA-L 2018; design §5 "Skeleton planner").

#include <optional>
#include <string>

#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/hand/hand_model.hpp"
#include "vhgrasp/meshing/skeleton.hpp"
#include "vhgrasp/planning/geometric_filter.hpp"
#include "vhgrasp/planning/grasp_trial.hpp"
#include "vhgrasp/planning/surface_planner.hpp"

namespace vhgrasp::planning {

/// Grasps from the mesh's curve skeleton. Skeleton vertices of degree > 2 are branches; vertices within
/// branch_clearance_m of a branch are not graspable; the rest form chains (segments between endpoints and
/// branches). Along each chain, every interval_m of arc length, the surface points mapped to the chain within
/// a slab around the grasp point are projected onto the plane normal to the chain (the local grasping plane);
/// PCA of the projections gives the cross-section's extents. Thickness (the smaller extent) below
/// precision_max_m gives a precision grasp, below power_max_m a power grasp, else none. A round cross-section
/// (extent ratio < round_ratio) is approached from round_directions directions in the plane, an elongated one
/// along ± its major axis (and along ± its minor axis when the hand spans the major extent); each approach
/// with two rolls (the closing direction across the chain, and its reverse). Every hypothesis goes through
/// GraspTrial aimed at the skeleton point. Deterministic; the result does not depend on the thread count.
/// Const and thread-safe.
class SkeletonPlanner {
 public:
  struct Options {
    meshing::Skeletonizer::Options skeleton;
    /// Arc-length spacing of grasp points along a chain [m].
    double interval_m = 0.01;
    /// Skeleton vertices closer than this to a branch vertex are not graspable [m].
    double branch_clearance_m = 0.02;
    /// Cross-sections thinner than this get a precision grasp [m]; 0: 0.25 × the hand's aperture (the paper's
    /// 20 mm was for a hand with about an 80 mm opening).
    double precision_max_m = 0.0;
    /// Cross-sections thinner than this (and not precision) get a power grasp; thicker ones none [m]; 0:
    /// 0.75 × the hand's aperture (the paper's 60 mm).
    double power_max_m = 0.0;
    /// Extent ratio (major / minor) below which a cross-section counts as round.
    double round_ratio = 1.3;
    /// Approach directions around a round cross-section.
    int round_directions = 8;
    /// Preshapes for the two grasp types; a name the hand lacks falls back to "open" (noted in the result).
    std::string precision_preshape = "precision";
    std::string power_preshape = "power";
    /// S5's approach limits applied while planning (the pipeline gives its filter's): approaches S5 would
    /// drop are not tried. None: every approach.
    std::optional<GeometricFilter::Options> reach;
    /// Grasps wanted (0: every accepted hypothesis).
    int hypotheses = 50;
    double min_separation_m = 0.005;
    double min_separation_rad = 0.1745;
    GraspTrial::Options trial;
    void Validate() const;
  };

  SkeletonPlanner(const hand::HandModel& hand, Options options);
  const Options& options() const { return options_; }

  /// Plans on a closed single-component mesh. Throws InvalidArgument when the skeleton cannot be computed
  /// (see Skeletonizer::Run); the pipeline then falls back to the surface planner.
  /// pool: runs the hypotheses (none: the calling thread); the result does not depend on it.
  PlannerResult Plan(const TriangleMesh& mesh, const ThreadPool* pool = nullptr) const;
  /// The same with a prepared trial; skeleton given when already computed.
  PlannerResult Plan(const GraspTrial& trial, const meshing::Skeleton* skeleton = nullptr,
                     const ThreadPool* pool = nullptr) const;

 private:
  const hand::HandModel& hand_;
  Options options_;
  int roll_period_ = 1;  ///< HandRollPeriod: 2 for a hand a half-turn leaves unchanged (one of each pair)
};

}  // namespace vhgrasp::planning
