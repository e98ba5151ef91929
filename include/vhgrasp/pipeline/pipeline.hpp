#pragma once
/// \file
/// The pipeline S1 → S2 → S3 → S4 → S5 → S6 → S7 on one scene cloud (design §1): segmentation, k touches
/// through a touch callback (a simulator or a robot driver) with the GPIS refitted after each, hypotheses,
/// the table / reach filter, scoring and ranking. The one place the stages are chained: vhgrasp-plan,
/// vhgrasp-sim and vhgrasp-eval all run it.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vhgrasp/core/contact.hpp"
#include "vhgrasp/core/grasp.hpp"
#include "vhgrasp/core/point_cloud.hpp"
#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/core/timer.hpp"
#include "vhgrasp/core/triangle_mesh.hpp"
#include "vhgrasp/exploration/touch_explorer.hpp"
#include "vhgrasp/gpis/gpis.hpp"
#include "vhgrasp/hand/hand_model.hpp"
#include "vhgrasp/meshing/marching_cubes.hpp"
#include "vhgrasp/nn/network.hpp"
#include "vhgrasp/perception/segmenter.hpp"
#include "vhgrasp/planning/geometric_filter.hpp"
#include "vhgrasp/planning/grasp_trial.hpp"
#include "vhgrasp/planning/skeleton_planner.hpp"
#include "vhgrasp/planning/surface_planner.hpp"
#include "vhgrasp/scoring/scorer.hpp"

namespace vhgrasp::pipeline {

/// What S1–S3 made: the segmented scene, the touches and the GPIS fitted to everything.
struct Estimate {
  perception::SegmentedScene scene;            ///< S1: table, scene frame (T_CW), object points in W
  exploration::ExplorationResult exploration;  ///< S2 + S3: touches tried and made, the final model (W)
  std::vector<Contact> contacts_W;             ///< every touch the model saw (given and made), in W
  gpis::FitReport fit;                         ///< S3, the last fit
  Timings timings;  ///< S1, S2 (planning and making the touches), S3 (the fits and their meshes) [ms]
  std::vector<std::string> notes;  ///< warnings (fewer touches than asked, a planner fell back, ...)
  /// The touches in the cloud frame C (normals kept as the model saw them).
  std::vector<Contact> ContactsInCloudFrame() const;
};

/// What a whole pipeline run produced.
struct PlanResult : Estimate {
  TriangleMesh mesh_W;           ///< S4: the estimated surface in W (no vertex_scalar: S4-S7 do not read the
                                 ///< variance; exploration.model->PredictBatch gives it where wanted)
  TriangleMesh planning_mesh_W;  ///< the decimated copy the planners closed the hand on
  planning::PlannerResult surface;   ///< S4 surface planner (empty when off)
  planning::PlannerResult skeleton;  ///< S4 skeleton planner (empty when off or when it fell back)
  planning::FilterResult filter;     ///< S5; filter.kept: the candidates in planner order, unscored
  std::vector<Grasp> grasps;         ///< S6 + S7: the candidates scored, best first, in W
  /// The second look (Pipeline::Options::retry_below_candidates), when one was taken.
  struct Retry {
    int first_kept = 0;     ///< candidates S5 kept on the first estimate
    int refitted_kept = 0;  ///< and on the one refitted with free space at the object's foot
    int foot_points = 0;    ///< the foot's free-space candidates S1 found for it
    std::string failed;     ///< why the second look could not be taken (its S1 or S3 threw); else empty
    /// This result is the refitted one: it kept more (a failed look kept none).
    bool used() const { return refitted_kept > first_kept; }
  };
  std::optional<Retry> retry;
  /// Why no grasp survived, stage by stage, and which options to loosen; empty when some did.
  std::string NoGraspExplanation() const;
  std::string Report() const;  ///< one paragraph per stage
};

/// What one run is given besides the cloud: the touches known before (for example read from a file), the
/// touch callback that makes new ones, and the run's seed and worker pool. Nothing here is kept by the
/// Pipeline.
struct RunArgs {
  /// Touches made before the run, in the cloud frame C (outward normals optional).
  std::vector<Contact> contacts_C;
  /// Makes one touch: target and approach in the cloud frame C, the contact returned in C (or nothing on a
  /// miss). Called Options::exploration.touches times at most, from the calling thread; may be empty when
  /// no touches are asked for.
  exploration::TouchFunction touch_C;
  /// Seed of every random choice of the run (the surface planner's samples); the same seed gives the same
  /// result.
  std::uint64_t seed = 1;
  /// The workers of every stage's loops, owned by the caller (one pool for many runs); none: every stage
  /// runs on the calling thread. The result does not depend on it.
  const ThreadPool* pool = nullptr;
  /// Called with the stage's name ("S1 segmentation", "S2 touch 1", "S3 GPIS fit", ...) as each stage
  /// starts; may be empty. For progress display; called on the calling thread.
  std::function<void(std::string_view stage)> progress;
  /// Called after every S3 fit with the touches made so far, the model and its (coarse) mesh in W, and the
  /// scene frame T_CW; may be empty (the simulator measures how the estimate improves with it).
  std::function<void(int touches, const gpis::Model& model, const TriangleMesh& mesh_W,
                     const Eigen::Isometry3d& T_CW)>
      on_fit;
};

/// S4's planners and S5 on one surface: what Pipeline::PlanOnMesh returns.
struct MeshPlan {
  planning::PlannerResult surface;   ///< S4 surface planner (empty when off)
  planning::PlannerResult skeleton;  ///< S4 skeleton planner (empty when off or when it fell back)
  planning::FilterResult filter;     ///< S5; filter.kept: the candidates in planner order, unscored
  std::vector<std::string> notes;    ///< a planner that fell back
  Timings timings;                   ///< S4_skeleton, S4_surface, S5 [ms]
};

/// Composes the stages from one Options struct. Const and thread-safe; the hand must outlive it.
class Pipeline {
 public:
  struct Options {
    perception::Segmenter::Options segmenter;
    /// S2 + S3: the number of touches (`exploration.touches`, 0 with touches from a file), where to touch,
    /// and the GPIS (`exploration.gpis`) fitted after each touch and used by S4–S6.
    exploration::TouchExplorer::Options exploration;
    /// S4 marching cubes. Its solid_above is the table (z = 0 of W) unless the caller set one: the one-view
    /// GPIS extends under the table, and nothing of the object can be there.
    meshing::MarchingCubes::Options meshing;
    /// Cut the estimate at the table (meshing.solid_above and exploration.meshing.solid_above = z = 0 of W
    /// when unset: S4's mesh and the mesh S2 takes its touch targets from); false keeps the GPIS's own
    /// surface.
    bool cut_at_table = true;
    /// The estimated mesh is decimated to at most this many faces for planning (closing and collision cost
    /// grows with the faces; a 5 mm GPIS mesh of a box has ~24 k) [faces].
    int planning_max_faces = 3000;
    bool use_surface_planner = true;
    bool use_skeleton_planner = true;
    /// Grasps wanted from each planner (it replaces the planners' own `hypotheses`, which the pipeline does
    /// not read).
    int hypotheses = 50;
    /// The one approach-close-score step both planners run (it replaces the planners' own `trial`). Its
    /// obstacle plane is the table, z = table_clearance_m in W, set by the pipeline from `filter`.
    planning::GraspTrial::Options trial;
    planning::SurfacePlanner::Options surface;
    planning::SkeletonPlanner::Options skeleton;
    planning::GeometricFilter::Options filter;
    scoring::Method method = scoring::Method::kBaseline;
    /// S6's network for method kNetwork (a .vgnn made for this hand: nn::Network::hand() must be empty or
    /// the hand's name).
    std::shared_ptr<const nn::Network> model;
    /// A second look when S5 keeps fewer than this many candidates (0: never): S1 once more on the same
    /// cloud with free space at the object's foot (segmenter.free_space_foot_points = retry_foot_points),
    /// S3 refitted on the same touches (none is made again), S4–S5 on that estimate; the plan with more
    /// candidates is kept (the first on a tie), PlanResult::retry and a note say what was tried. The foot
    /// costs the five-finger hand's picks where it is on for every scene (measured on the validation objects)
    /// and gives the 8 cm jaw candidates on the 7.9 cm sponge, whose one-view estimate is too wide at its
    /// foot: used only where the first estimate gave nothing, it changes no scene that had a candidate.
    int retry_below_candidates = 1;
    /// The foot's free-space candidates of the second look, in [0, 5000] (at most 5000 -
    /// segmenter.free_space_points are asked for: the GPIS takes 5000 candidates in all); no second look
    /// when that is not more than segmenter.free_space_foot_points or free space is off
    /// (segmenter.free_space_points = 0). 400: on the parallel jaw's second looks it gave 5 of the 6
    /// validation sponge scenes the jaw's true mesh grasps a candidate (200: 4, 1000: 5), and 3 of 22 scenes
    /// of training boxes 7.2–7.9 cm across (200: 1, 1000: 2).
    int retry_foot_points = 400;
    void Validate() const;
  };

  /// Throws InvalidArgument for invalid options, and for a scoring method that cannot be built.
  Pipeline(const hand::HandModel& hand, Options options);
  const Options& options() const { return options_; }
  const hand::HandModel& hand() const { return hand_; }

  /// S1 → S7: plans grasps for the object on the table in scene_C (Perceive, then Candidates with its second
  /// look where S5 keeps too few, then ScoreAndRank). Throws NotFoundError (stage "S1") when no object is
  /// found, Error when the surface cannot be estimated. An empty grasp list is a result, not an error (see
  /// NoGraspExplanation).
  PlanResult Run(const PointCloud& scene_C, const RunArgs& args = {}) const;

  /// S1 → S3 only: segmentation, the touches, the fitted GPIS.
  Estimate Perceive(const PointCloud& scene_C, const RunArgs& args = {}) const;

  /// S4 → S5 on an estimate Perceive made of scene_C: the candidates (in result.filter.kept) with nothing
  /// scored yet (result.grasps empty), and the second look on scene_C when they are too few
  /// (Options::retry_below_candidates). What the evaluation runs once per scene before every method ranks
  /// the same candidates.
  PlanResult Candidates(const PointCloud& scene_C, Estimate estimate, const RunArgs& args = {}) const;

  /// S4's planners and S5 on a given surface in W (closed, outward-facing, the table at z = 0), as
  /// Candidates runs them on the estimate's decimated mesh: the planners close the hand on mesh_W as given
  /// (decimate a fine mesh to options().planning_max_faces first: closing costs grow with the faces). Uses
  /// args.seed and args.pool. The evaluation runs it on the true mesh: what a perfect estimate would give.
  MeshPlan PlanOnMesh(const TriangleMesh& mesh_W, const RunArgs& args = {}) const;

  /// S6 + S7: the pipeline's scorer on result's candidates, written into result.grasps, best first; the
  /// scorer's loops on pool (none: the calling thread), the scores the same either way.
  void ScoreAndRank(PlanResult& result, const ThreadPool* pool = nullptr) const;

 private:
  /// options().exploration with the table as the targets' solid_above (Options::cut_at_table).
  exploration::TouchExplorer::Options ExplorerOptions() const;
  /// S4 → S5 on the estimate as it is (Candidates without the second look).
  PlanResult CandidatesOn(Estimate estimate, const RunArgs& args) const;
  /// The second look on r (too few candidates): replaces r by the refitted plan when it keeps more.
  void SecondLook(const PointCloud& scene_C, PlanResult& r, const RunArgs& args) const;

  const hand::HandModel& hand_;
  Options options_;
  std::unique_ptr<scoring::Scorer> scorer_;
};

/// Writes a .glb for a person to look at, in the cloud frame C: the scene cloud (thinned to about 60 000
/// points), the object's points, the estimated mesh coloured by GP variance, and the hand closed at each of
/// the top grasps (the best one green, the others blue). Atomic; throws IoError.
void ExportPlanGlb(const std::filesystem::path& path, const PointCloud& scene_C, const PlanResult& result,
                   const hand::HandModel& hand, int top);

}  // namespace vhgrasp::pipeline
