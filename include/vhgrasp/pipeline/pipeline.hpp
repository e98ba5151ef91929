#pragma once
/// \file
/// The planning pipeline S1 → S3 → S4 → S5 → S6 → S7 on one scene cloud plus optional touches (design §1).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "vhgrasp/core/contact.hpp"
#include "vhgrasp/core/grasp.hpp"
#include "vhgrasp/core/point_cloud.hpp"
#include "vhgrasp/core/timer.hpp"
#include "vhgrasp/core/triangle_mesh.hpp"
#include "vhgrasp/gpis/gpis.hpp"
#include "vhgrasp/hand/hand_model.hpp"
#include "vhgrasp/meshing/marching_cubes.hpp"
#include "vhgrasp/perception/segmenter.hpp"
#include "vhgrasp/planning/geometric_filter.hpp"
#include "vhgrasp/planning/skeleton_planner.hpp"
#include "vhgrasp/planning/surface_planner.hpp"

namespace vhgrasp::pipeline {

/// How S6 scores grasps.
enum class ScoringMethod {
  kBaseline,  ///< the planner's own wrench-space quality on the estimated mesh (the paper's baseline)
  kNetwork,   ///< the 3D CNN on grasp-aligned voxel views (needs a trained model)
};
std::string_view ToString(ScoringMethod method);
/// Parses "baseline" or "dnn"; throws InvalidArgument otherwise.
ScoringMethod ParseScoringMethod(std::string_view text);

/// What a pipeline run produced.
struct PlanResult {
  perception::SegmentedScene scene;  ///< S1: table, scene frame (T_CW), object points in W
  gpis::FitReport fit;               ///< S3
  TriangleMesh mesh_W;               ///< S4: the estimated surface in W, GP variance per vertex
  TriangleMesh planning_mesh_W;      ///< the decimated copy the planners closed the hand on
  planning::PlannerResult surface;   ///< S4 surface planner (empty when off)
  planning::PlannerResult skeleton;  ///< S4 skeleton planner (empty when off or when it fell back)
  planning::FilterResult filter;     ///< S5
  std::vector<Grasp> grasps;         ///< S6 + S7: scored, best first, in W
  Timings timings;                   ///< S1, S3, S4_mesh, S4_surface, S4_skeleton, S5, S6, S7 [ms]
  std::vector<std::string> notes;    ///< warnings (a planner that fell back, ...)
  /// Why no grasp survived, stage by stage, and which options to loosen; empty when some did.
  std::string NoGraspExplanation() const;
  std::string Report() const;  ///< one paragraph per stage
};

/// Composes the stages from one Options struct. Const and thread-safe; the hand must outlive it.
class Pipeline {
 public:
  struct Options {
    perception::Segmenter::Options segmenter;
    gpis::Gpis::Options gpis;
    meshing::MarchingCubes::Options meshing;
    /// The estimated mesh is decimated to at most this many faces for planning (closing and collision cost
    /// grows with the faces; a 5 mm GPIS mesh of a box has ~24 k) [faces].
    int planning_max_faces = 3000;
    bool use_surface_planner = true;
    bool use_skeleton_planner = true;
    planning::SurfacePlanner::Options surface;
    planning::SkeletonPlanner::Options skeleton;
    planning::GeometricFilter::Options filter;
    ScoringMethod method = ScoringMethod::kBaseline;
    /// Seed of every random choice (the surface planner's samples).
    std::uint64_t seed = 1;
    /// Threads for every stage (0: all cores); the result does not depend on it.
    int threads = 0;
    /// Called with the stage's name ("S1", "S3", "S4 mesh", ...) as each stage starts; may be empty. For
    /// progress display; called on the thread that runs the pipeline.
    std::function<void(std::string_view stage)> progress;
    void Validate() const;
  };

  Pipeline(const hand::HandModel& hand, Options options);
  const Options& options() const { return options_; }

  /// Plans grasps for the object on the table in scene_C; contacts_C: touches in the same frame C (outward
  /// normals optional). Throws NotFoundError (stage "S1") when no object is found, Error when the surface
  /// cannot be estimated. An empty grasp list is a result, not an error (see NoGraspExplanation).
  PlanResult Run(const PointCloud& scene_C, const std::vector<Contact>& contacts_C = {}) const;

 private:
  const hand::HandModel& hand_;
  Options options_;
};

/// Writes a .glb for a person to look at, in the cloud frame C: the scene cloud (thinned to about 60 000
/// points), the object's points, the estimated mesh coloured by GP variance, and the hand closed at each of
/// the top grasps (the best one green, the others blue). Atomic; throws IoError.
void ExportPlanGlb(const std::filesystem::path& path, const PointCloud& scene_C, const PlanResult& result,
                   const hand::HandModel& hand, int top);

}  // namespace vhgrasp::pipeline
