#pragma once
/// \file
/// S4 surface planner: approach along the inward surface normal, as Simox's generic grasp planner does
/// (design §5 "Surface planner").

#include <cstdint>
#include <string>
#include <vector>

#include "vhgrasp/core/grasp.hpp"
#include "vhgrasp/core/timer.hpp"
#include "vhgrasp/core/triangle_mesh.hpp"
#include "vhgrasp/hand/hand_model.hpp"
#include "vhgrasp/planning/grasp_trial.hpp"

namespace vhgrasp::planning {

/// What a planner returns.
struct PlannerResult {
  std::vector<Grasp> grasps;  ///< accepted, distinct, in the order they were found (planning frame)
  int attempts = 0;           ///< hypotheses tried
  OutcomeCounts outcomes;     ///< per TrialOutcome name
  Timings timings;
  std::vector<std::string> notes;
  std::string Report() const;  ///< one paragraph
};

/// Random surface points of the estimated mesh (area-weighted), approach = −(face normal), random roll about
/// the approach; each hypothesis goes through GraspTrial (approach until contact, back off, close, ε) and is
/// kept when in force closure with ε ≥ min_quality and distinct from those kept before. Hypotheses are drawn
/// from per-point random streams and evaluated in fixed blocks, so the result does not depend on the thread
/// count. Const and thread-safe.
class SurfacePlanner {
 public:
  struct Options {
    /// Grasps wanted; planning stops when this many are kept.
    int hypotheses = 50;
    /// Largest number of hypotheses tried (the attempt budget).
    int max_attempts = 600;
    /// Rolls tried at each surface point, evenly spaced from a random start.
    int roll_samples = 2;
    /// Preshape the hand approaches and closes from (a name in the hand file).
    std::string preshape = "open";
    /// Two grasps closer than both of these are the same hypothesis [m], [rad].
    double min_separation_m = 0.005;
    double min_separation_rad = 0.1745;
    std::uint64_t seed = 1;
    /// Threads over hypotheses (0: all cores); the result does not depend on it.
    int threads = 0;
    GraspTrial::Options trial;
    void Validate() const;
  };

  SurfacePlanner(const hand::HandModel& hand, Options options);
  const Options& options() const { return options_; }

  /// Plans on mesh (closed, outward-facing, in the planning frame W). Throws InvalidArgument for a mesh
  /// without faces or a preshape the hand lacks.
  PlannerResult Plan(const TriangleMesh& mesh) const;
  /// The same with a trial prepared for the mesh (shared with other planners).
  PlannerResult Plan(const GraspTrial& trial) const;

 private:
  const hand::HandModel& hand_;
  Options options_;
};

}  // namespace vhgrasp::planning
