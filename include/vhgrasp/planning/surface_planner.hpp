#pragma once
/// \file
/// S4 surface planner: approach along the inward surface normal, as Simox's generic grasp planner does
/// (design §5 "Surface planner").

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "vhgrasp/core/grasp.hpp"
#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/core/timer.hpp"
#include "vhgrasp/core/triangle_mesh.hpp"
#include "vhgrasp/hand/hand_model.hpp"
#include "vhgrasp/planning/geometric_filter.hpp"
#include "vhgrasp/planning/grasp_trial.hpp"

namespace vhgrasp::planning {

/// What a planner returns.
struct PlannerResult {
  std::vector<Grasp> grasps;  ///< accepted, distinct, in the order they were found (planning frame)
  int attempts = 0;           ///< hypotheses tried
  int closed = 0;             ///< of those, the ones whose fingers were closed (the costly step)
  OutcomeCounts outcomes;     ///< per TrialOutcome name
  std::map<std::string, int> kept_by_preshape;  ///< grasps kept, per preshape
  Timings timings;
  std::vector<std::string> notes;
  std::string Report() const;  ///< one paragraph
};

/// Random surface points of the estimated mesh (area-weighted), approach = −(face normal), several rolls
/// about the approach and the hand's preshapes in turn; each hypothesis goes through GraspTrial (approach
/// until contact, execute, ε) and is kept when in force closure with ε ≥ min_quality and distinct from those
/// kept before. With S5's limits given (Options::reach), only faces whose approach S5 keeps (not from below,
/// inside the reach cone) are sampled, and with the trial's obstacle plane (the table) a hypothesis whose
/// open hand is in the table is dropped before the approach, so the closing budget goes to hypotheses a
/// table-top robot can execute. Hypotheses are drawn from per-point random streams and evaluated in fixed
/// blocks, so the result does not depend on the thread count. Const and thread-safe.
class SurfacePlanner {
 public:
  struct Options {
    /// Grasps wanted; planning stops when this many are kept.
    int hypotheses = 50;
    /// Largest number of hypotheses drawn (cheap ones dropped before closing included): 12000, enough for
    /// both closing budgets below where one in ten is dropped before closing (a screwdriver lying on the
    /// table: 5280 drawn for 4800 closed).
    int max_attempts = 12000;
    /// Largest number of hypotheses closed (the closing budget: the cost of planning).
    /// 2400: a scene whose hypotheses mostly fail (a low object) spends it, others find their grasps long
    /// before (the 307 k synthetic scene: 72 closings). On the validation objects, five-finger hand: from 600
    /// to 1200 the oracle 82 → 85 %, from 1200 to 2400 87 → 90 % and the scenes with ≥ 20
    /// candidates 76 → 83 (the lying banana 2 → 7 of 10), at more planning on such scenes (the sponge's:
    /// 2.1 → 3.4 s on 2 cores shared with a CI run).
    int max_closings = 2400;
    /// When fewer than enough_grasps (at most hypotheses) are kept once max_closings hypotheses were closed,
    /// up to extra_closings more (0: none): on a thin or low object grasps of the five-finger hand are rare
    /// on its one-view estimate (1 in 150–2400 closings), and a plan that takes twice as long is better than
    /// none. On the 24 vhgrasp-sim scenes of the validation scans: 2400 → 4800 closings made a lying
    /// screwdriver's 0 grasps 17, the sponges' 1 and 15 grasps 5 and 27 (its surface planner 1.3 → 2.7 s on 2
    /// cores); a scene that finds enough_grasps in the first budget stops there as before. Only where the
    /// hand can span the estimate: its footprint's width across its minor axis at most the hand's aperture
    /// (HandAperture); a hand that cannot (the 8 cm jaw on a 10 cm can) finds nothing in them, and the
    /// report says so.
    int extra_closings = 2400;
    int enough_grasps = 20;
    /// Rolls tried at each surface point, evenly spaced from a random start (the hand is not symmetric
    /// about its approach: a roll of 90° may clear the table where another does not), over a whole turn, or
    /// over half a turn for a hand a half-turn leaves unchanged (HandRollPeriod: a parallel jaw), whose
    /// other half would repeat the same grasps.
    int roll_samples = 4;
    /// Preshapes tried (names in the hand file), one per roll in turn from a random first; empty: every
    /// preshape of the hand. The report counts the grasps kept per preshape.
    std::vector<std::string> preshapes;
    /// Share of the surface points given to top-down hypotheses instead (planner "top"): aimed at the
    /// estimate's footprint midline (a random station along its major axis, near its minor centre), straight
    /// down, the rolls starting with the fingers closing across the footprint, each then tilted about the
    /// hand's x (the fingers' curling axis) by a random signed angle of at most top_tilt_max_deg, so that the
    /// thumb side or the fingers' side comes lower (a short thumb meets a low object only so). Low objects (a
    /// can lying flat, a sponge) have no side grasp that clears the table; these find their top grasps far
    /// more often than random surface points do. 0: none.
    double top_fraction = 0.5;
    double top_tilt_max_deg = 20.0;
    /// Start at top_fraction and, after every block of hypotheses, give the top and the other (side)
    /// hypotheses shares in proportion to how many of their closings were kept so far (within [0.1, 0.9]): a
    /// low object's side hypotheses rarely clear the table, a tall one's top hypotheses rarely close on
    /// anything. Off, or with top_fraction 0 or 1: the share stays top_fraction. Deterministic: the share
    /// changes only between the fixed blocks hypotheses are evaluated in.
    bool adaptive_top_fraction = true;
    /// Once grasps were kept, this share of each later block's hypotheses refines one of them (chosen at
    /// random among those kept before the block): its TCP moved across its approach by 0.3–1 ×
    /// refine_distance_m and the hand turned about its approach and tilted about its x by up to
    /// ±refine_angle_deg each, with its preshape; the grasp keeps its planner's name. A force-closure grasp's
    /// neighbours mostly hold too, where a fresh hypothesis on a low object rarely does (the lying sponge:
    /// median 5 grasps from 2400 closings without). 0: none.
    /// Only where fresh hypotheses are kept at less than refine_below_yield per closing (counted from the
    /// first block of 16 closings on): a scene that finds its grasps readily keeps its candidates as
    /// sampled, and the baseline's pick among them (with refinement everywhere, the neighbours of the grasp
    /// of highest ε on the estimate crowd the top of the ranking: the validation baseline lost 2–3 points).
    double refine_fraction = 0.5;
    double refine_below_yield = 0.1;
    double refine_distance_m = 0.01;
    double refine_angle_deg = 8.0;
    /// S5's approach limits applied while sampling (the pipeline gives its filter's); none: every face.
    std::optional<GeometricFilter::Options> reach;
    /// Two grasps closer than both of these are the same hypothesis [m], [rad].
    double min_separation_m = 0.005;
    double min_separation_rad = 0.1745;
    std::uint64_t seed = 1;
    GraspTrial::Options trial;
    void Validate() const;
  };

  SurfacePlanner(const hand::HandModel& hand, Options options);
  const Options& options() const { return options_; }

  /// Plans on mesh (closed, outward-facing, in the planning frame W). Throws InvalidArgument for a mesh
  /// without faces; the constructor throws for a preshape the hand lacks. pool: runs the hypotheses (none:
  /// the calling thread); the result does not depend on it.
  PlannerResult Plan(const TriangleMesh& mesh, const ThreadPool* pool = nullptr) const;
  /// The same with a trial prepared for the mesh (shared with other planners).
  PlannerResult Plan(const GraspTrial& trial, const ThreadPool* pool = nullptr) const;

 private:
  const hand::HandModel& hand_;
  Options options_;
  std::vector<std::string> preshapes_;  ///< options_.preshapes, or every preshape of the hand
  int roll_period_ = 1;                 ///< HandRollPeriod: 2 for a hand a half-turn leaves unchanged
};

}  // namespace vhgrasp::planning
