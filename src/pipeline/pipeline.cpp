#include "vhgrasp/pipeline/pipeline.hpp"

#include <iomanip>
#include <sstream>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/io/mesh_io.hpp"
#include "vhgrasp/meshing/decimate.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
#include "vhgrasp/planning/baseline_scorer.hpp"
#include "vhgrasp/planning/grasp_trial.hpp"

namespace vhgrasp::pipeline {

std::string_view ToString(ScoringMethod method) {
  return method == ScoringMethod::kBaseline ? "baseline" : "dnn";
}

ScoringMethod ParseScoringMethod(std::string_view text) {
  if (text == "baseline") return ScoringMethod::kBaseline;
  if (text == "dnn") return ScoringMethod::kNetwork;
  throw InvalidArgument("scoring method '" + std::string(text) + "': expected baseline or dnn");
}

void Pipeline::Options::Validate() const {
  segmenter.Validate();
  gpis.Validate();
  meshing.Validate();
  if (planning_max_faces < 100) {
    throw InvalidArgument("Pipeline::Options::planning_max_faces = " + std::to_string(planning_max_faces) +
                          "; must be >= 100");
  }
  if (!use_surface_planner && !use_skeleton_planner) {
    throw InvalidArgument("Pipeline::Options: at least one planner (surface, skeleton) must be on");
  }
  surface.Validate();
  skeleton.Validate();
  filter.Validate();
  if (method == ScoringMethod::kNetwork) {
    throw InvalidArgument(
        "Pipeline::Options::method = dnn: no trained network exists yet (models/ holds none and the network "
        "engine is not part of this version); use baseline");
  }
}

Pipeline::Pipeline(const hand::HandModel& hand, Options options) : hand_(hand), options_(std::move(options)) {
  options_.meshing.threads = options_.threads;
  options_.surface.threads = options_.threads;
  options_.skeleton.threads = options_.threads;
  options_.surface.seed = options_.seed;
  // The table, z = 0 of W: hypotheses into it are dropped before closing (S5 still checks the approach).
  const Eigen::Vector4d table(0.0, 0.0, 1.0, -options_.filter.table_clearance_m);
  options_.surface.trial.obstacle_plane = table;
  options_.skeleton.trial.obstacle_plane = table;
  options_.Validate();
}

PlanResult Pipeline::Run(const PointCloud& scene_C, const std::vector<Contact>& contacts_C) const {
  const Options& o = options_;
  PlanResult r;
  const auto stage = [&](std::string_view name) {
    if (o.progress) o.progress(name);
  };
  stage("S1 segmentation");
  {
    ScopedTimer t(r.timings, "S1");
    r.scene = perception::Segmenter(o.segmenter).Run(scene_C);
  }
  const Eigen::Isometry3d T_WC = r.scene.T_CW.inverse();
  std::vector<Contact> contacts_W = contacts_C;
  for (Contact& c : contacts_W) {
    c.point = T_WC * c.point;
    if (c.normal) c.normal = T_WC.linear() * *c.normal;
  }
  stage("S3 GPIS fit");
  const gpis::Model model = [&] {
    ScopedTimer t(r.timings, "S3");
    try {
      return gpis::Gpis(o.gpis).Fit(r.scene.reduced_W, contacts_W);
    } catch (const InvalidArgument& e) {
      // The options were valid (checked at construction): it is the segmented object that cannot be fitted.
      const Eigen::Vector3d e_W = r.scene.extent_W();
      std::ostringstream m;
      m << std::setprecision(3) << "S3: cannot fit a surface to the segmented object (extent " << e_W.x()
        << " × " << e_W.y() << " × " << e_W.z() << " m): " << e.what()
        << ". Is it one object? Choose another cluster (--cluster N) or crop (--crop_box_C)";
      throw Error(m.str());
    }
  }();
  r.fit = model.report();
  stage("S4 marching cubes");
  {
    ScopedTimer t(r.timings, "S4_mesh");
    r.mesh_W = meshing::MarchingCubes(o.meshing).Run(model).mesh;
    r.planning_mesh_W = meshing::Decimate(r.mesh_W, o.planning_max_faces);
  }
  std::vector<Grasp> grasps;
  bool run_surface = o.use_surface_planner;
  if (o.use_skeleton_planner) {
    stage("S4 skeleton planner");
    ScopedTimer t(r.timings, "S4_skeleton");
    try {
      const planning::GraspTrial trial(hand_, r.planning_mesh_W, o.skeleton.trial);
      r.skeleton = planning::SkeletonPlanner(hand_, o.skeleton).Plan(trial);
      grasps.insert(grasps.end(), r.skeleton.grasps.begin(), r.skeleton.grasps.end());
    } catch (const Error& e) {
      r.notes.push_back(std::string("skeleton planner failed (") + e.what() +
                        "); falling back to the surface planner");
      run_surface = true;
    }
  }
  if (run_surface) {
    stage("S4 surface planner");
    ScopedTimer t(r.timings, "S4_surface");
    const planning::GraspTrial trial(hand_, r.planning_mesh_W, o.surface.trial);
    r.surface = planning::SurfacePlanner(hand_, o.surface).Plan(trial);
    grasps.insert(grasps.end(), r.surface.grasps.begin(), r.surface.grasps.end());
  }
  stage("S5 filter");
  {
    ScopedTimer t(r.timings, "S5");
    r.filter = planning::GeometricFilter(hand_, o.filter).Run(grasps);
  }
  r.grasps = r.filter.kept;
  {
    ScopedTimer t(r.timings, "S6");
    planning::BaselineScorer().Score(r.grasps);
  }
  {
    ScopedTimer t(r.timings, "S7");
    planning::RankByScore(r.grasps);
  }
  return r;
}

std::string PlanResult::NoGraspExplanation() const {
  if (!grasps.empty()) return "";
  std::ostringstream o;
  const std::size_t planned = surface.grasps.size() + skeleton.grasps.size();
  o << "no feasible grasp: S4 kept " << planned << " hypotheses (surface: " << surface.Report()
    << "; skeleton: " << skeleton.Report() << ")";
  if (planned == 0) {
    o << ". Loosen S4: more attempts (--max_attempts), a lower --min_quality, or another --hand";
  } else {
    o << "; " << filter.Report()
      << ". Loosen S5: --reach_cone_deg (180 disables the cone), --max_approach_elevation_deg, "
         "--table_clearance_m";
  }
  for (const auto& n : notes) o << "; " << n;
  return o.str();
}

std::string PlanResult::Report() const {
  std::ostringstream o;
  o << scene.Report() << "\n";
  o << fit.Report() << "\n";
  o << "S4 estimated mesh " << mesh_W.num_faces() << " faces (planning copy " << planning_mesh_W.num_faces()
    << "), volume " << meshing::SignedVolume(mesh_W) << " m^3\n";
  if (surface.attempts > 0) o << "S4 surface planner: " << surface.Report() << "\n";
  if (skeleton.attempts > 0 || !skeleton.notes.empty())
    o << "S4 skeleton planner: " << skeleton.Report() << "\n";
  o << filter.Report() << "\n";
  o << "S6 baseline: score = the planner's epsilon on the estimated mesh\n";
  o << "S7 " << grasps.size() << " grasps ranked";
  if (!grasps.empty()) o << ", best score " << grasps.front().score << " (" << grasps.front().planner << ")";
  for (const auto& n : notes) o << "\nnote: " << n;
  return o.str();
}

void ExportPlanGlb(const std::filesystem::path& path, const PointCloud& scene_C, const PlanResult& r,
                   const hand::HandModel& hand, int top) {
  io::SceneExport out;
  const Eigen::Isometry3d& T_CW = r.scene.T_CW;
  const Eigen::Index step = std::max<Eigen::Index>(1, scene_C.size() / 60000);
  std::vector<int> keep;
  for (Eigen::Index i = 0; i < scene_C.size(); i += step) {
    if (scene_C.points.col(i).allFinite()) keep.push_back(static_cast<int>(i));
  }
  if (!keep.empty())
    out.AddPoints("scene cloud", scene_C.Select(keep), Eigen::Vector4f(0.6F, 0.6F, 0.6F, 1.0F));
  out.AddPoints("object points", r.scene.ObjectInCloudFrame(), Eigen::Vector4f(1.0F, 0.8F, 0.0F, 1.0F));
  TriangleMesh mesh = r.mesh_W;
  mesh.vertices = (T_CW.cast<float>() * mesh.vertices.colwise().homogeneous()).topRows<3>();
  out.AddMeshColoredByScalar("estimated surface (GP variance)", mesh);
  for (int i = 0; i < std::min<int>(top, static_cast<int>(r.grasps.size())); ++i) {
    const Grasp& g = r.grasps[static_cast<std::size_t>(i)];
    TriangleMesh h = hand.GeometryMesh(planning::GraspJointValues(hand, g));
    const Eigen::Isometry3d T = T_CW * g.pose_W * hand.tcp().inverse();
    h.vertices = (T.cast<float>() * h.vertices.colwise().homogeneous()).topRows<3>();
    out.AddMesh("grasp " + std::to_string(i + 1), h,
                i == 0 ? Eigen::Vector4f(0.1F, 0.8F, 0.2F, 0.8F) : Eigen::Vector4f(0.2F, 0.4F, 0.9F, 0.35F));
  }
  out.WriteGlb(path);
}

}  // namespace vhgrasp::pipeline
