#include "vhgrasp/pipeline/pipeline.hpp"

#include <chrono>
#include <iomanip>
#include <sstream>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/io/mesh_io.hpp"
#include "vhgrasp/meshing/decimate.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
#include "vhgrasp/scoring/grasp_network.hpp"

namespace vhgrasp::pipeline {
void Pipeline::Options::Validate() const {
  segmenter.Validate();
  exploration.Validate();
  meshing.Validate();
  if (planning_max_faces < 100) {
    throw InvalidArgument("Pipeline::Options::planning_max_faces = " + std::to_string(planning_max_faces) +
                          "; must be >= 100");
  }
  if (!use_surface_planner && !use_skeleton_planner) {
    throw InvalidArgument("Pipeline::Options: at least one planner (surface, skeleton) must be on");
  }
  if (hypotheses < 1 || hypotheses > 100000) {
    throw InvalidArgument("Pipeline::Options::hypotheses = " + std::to_string(hypotheses) +
                          "; must be in [1, 100000]");
  }
  if (retry_below_candidates < 0 || retry_below_candidates > 100000) {
    throw InvalidArgument("Pipeline::Options::retry_below_candidates = " +
                          std::to_string(retry_below_candidates) + "; must be in [0, 100000] (0: never)");
  }
  if (retry_foot_points < 0 || retry_foot_points > gpis::Gpis::kMaxFreeSpacePoints) {
    throw InvalidArgument("Pipeline::Options::retry_foot_points = " + std::to_string(retry_foot_points) +
                          "; must be in [0, " + std::to_string(gpis::Gpis::kMaxFreeSpacePoints) + "]");
  }
  trial.Validate();
  surface.Validate();
  skeleton.Validate();
  filter.Validate();
}

Pipeline::Pipeline(const hand::HandModel& hand, Options options) : hand_(hand), options_(std::move(options)) {
  options_.Validate();
  if (options_.method == scoring::Method::kNetwork && options_.model && !options_.model->hand().empty() &&
      options_.model->hand() != hand_.name()) {
    throw InvalidArgument("the network was trained for the hand '" + options_.model->hand() + "', not for '" +
                          hand_.name() + "': use that hand, or a model made for this one");
  }
  scorer_ = scoring::MakeScorer(options_.method, options_.model);
  // What depends on the hand is checked now, not after S1-S4 have run: a surface-planner preshape the hand
  // lacks (that planner also runs when the skeleton planner fails).
  planning::SurfacePlanner(hand_, options_.surface);
}

std::vector<Contact> Estimate::ContactsInCloudFrame() const { return Transformed(contacts_W, scene.T_CW); }

Estimate Pipeline::Perceive(const PointCloud& scene_C, const RunArgs& args) const {
  const Options& o = options_;
  if (o.exploration.touches > 0 && !args.touch_C) {
    throw InvalidArgument("Pipeline::Perceive: " + std::to_string(o.exploration.touches) +
                          " touches asked for (exploration.touches) but no touch function given");
  }
  const auto stage = [&](std::string_view name) {
    if (args.progress) args.progress(name);
  };
  Estimate e;
  stage("S1 segmentation");
  {
    ScopedTimer t(e.timings, "S1");
    e.scene = perception::Segmenter(o.segmenter).Run(scene_C);
  }
  const Eigen::Isometry3d& T_CW = e.scene.T_CW;
  const Eigen::Isometry3d T_WC = T_CW.inverse();
  const std::vector<Contact> earlier_W = Transformed(args.contacts_C, T_WC);

  // The explorer works in W; the touch function in C (what a robot driver or the simulator knows).
  exploration::TouchExplorer::Options explore = ExplorerOptions();
  if (args.on_fit) {
    explore.on_fit = [&](int touches, const gpis::Model& model, const TriangleMesh& mesh_W) {
      args.on_fit(touches, model, mesh_W, T_CW);
    };
  }
  int touch_index = 0;
  const exploration::TouchFunction touch_W = [&](const exploration::TouchTarget& target_W) {
    stage("S2 touch " + std::to_string(++touch_index));
    exploration::TouchTarget target_C = target_W;
    target_C.point = T_CW * target_W.point;
    target_C.approach = T_CW.linear() * target_W.approach;
    std::optional<Contact> c = args.touch_C(target_C);
    stage("S3 GPIS refit");  // the explorer refits after every touch
    if (c) c = Transformed(*c, T_WC);
    return c;
  };
  stage("S3 GPIS fit");
  {
    try {
      e.exploration = exploration::TouchExplorer(explore).Run(
          e.scene.reduced_W, e.scene.object_W, T_WC.translation(), Eigen::Vector4d(0, 0, 1, 0), earlier_W,
          touch_W, e.scene.free_space_W, e.scene.completion_W, args.pool);
    } catch (const InvalidArgument& err) {
      // The options were valid (checked at construction): it is the segmented object that cannot be fitted.
      const Eigen::Vector3d e_W = e.scene.extent_W();
      std::ostringstream m;
      m << std::setprecision(3) << "S3: cannot fit a surface to the segmented object (extent " << e_W.x()
        << " × " << e_W.y() << " × " << e_W.z() << " m): " << err.what()
        << ". Is it one object? Choose another cluster (--cluster N) or crop (--crop_box_C)";
      throw Error(m.str());
    }
  }
  // S2: planning the touches and making them; S3: the fits and their meshes (the explorer times each).
  const Timings& x = e.exploration.timings;
  e.timings.Add("S2", x.Get("plan") + x.Get("touch"));
  e.timings.Add("S3", x.Get("fit") + x.Get("mesh"));
  e.contacts_W = e.exploration.contacts;
  e.fit = e.exploration.model->report();
  e.notes = e.exploration.notes;
  return e;
}

exploration::TouchExplorer::Options Pipeline::ExplorerOptions() const {
  exploration::TouchExplorer::Options explore = options_.exploration;
  // S2's targets come from the estimate above the table, as S4's grasps do.
  if (options_.cut_at_table && !explore.meshing.solid_above)
    explore.meshing.solid_above = Eigen::Vector4d(0, 0, 1, 0);
  return explore;
}

PlanResult Pipeline::Candidates(const PointCloud& scene_C, Estimate estimate, const RunArgs& args) const {
  PlanResult r = CandidatesOn(std::move(estimate), args);
  SecondLook(scene_C, r, args);
  return r;
}

void Pipeline::SecondLook(const PointCloud& scene_C, PlanResult& r, const RunArgs& args) const {
  const Options& o = options_;
  const int kept = static_cast<int>(r.filter.kept.size());
  // The GPIS takes kMaxFreeSpacePoints candidates in all.
  const int foot_points =
      std::min(o.retry_foot_points, gpis::Gpis::kMaxFreeSpacePoints - o.segmenter.free_space_points);
  if (kept >= o.retry_below_candidates || o.segmenter.free_space_points == 0 ||
      foot_points <= o.segmenter.free_space_foot_points) {
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  PlanResult::Retry retry;
  retry.first_kept = kept;
  std::optional<PlanResult> second;
  try {
    if (args.progress) args.progress("S1 free space at the object's foot (second look)");
    perception::Segmenter::Options so = o.segmenter;
    so.free_space_foot_points = foot_points;
    Estimate e = r;  // the touches made, the first look's timings
    e.notes = r.exploration.notes;
    e.scene = perception::Segmenter(so).Run(scene_C);
    for (const auto& [name, n] : e.scene.counts) {
      if (name == "free_space_foot") retry.foot_points = static_cast<int>(n);
    }
    // The same cloud gives the same frame (the foot adds free space only); were it to differ, the touches
    // follow it.
    if (e.scene.T_CW.matrix() != r.scene.T_CW.matrix()) {
      const Eigen::Isometry3d to_new = e.scene.T_CW.inverse() * r.scene.T_CW;
      e.contacts_W = Transformed(e.contacts_W, to_new);
      e.exploration.contacts = Transformed(e.exploration.contacts, to_new);
    }
    if (args.progress) args.progress("S3 GPIS refit (second look)");
    // The explorer with no touch to make: one fit on everything, meshed as after the last touch.
    exploration::TouchExplorer::Options refit = ExplorerOptions();
    refit.touches = 0;
    exploration::ExplorationResult x = exploration::TouchExplorer(refit).Run(
        e.scene.reduced_W, e.scene.object_W, e.scene.T_CW.inverse().translation(),
        Eigen::Vector4d(0, 0, 1, 0), e.exploration.contacts, {}, e.scene.free_space_W, e.scene.completion_W,
        args.pool);
    e.exploration.model = std::move(x.model);
    e.exploration.mesh = std::move(x.mesh);
    e.fit = e.exploration.model->report();
    second = CandidatesOn(std::move(e), args);
  } catch (const Error& err) {
    retry.failed = err.what();
  }
  retry.refitted_kept = second ? static_cast<int>(second->filter.kept.size()) : 0;
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::string note = "S5 kept " + std::to_string(kept) + " candidate" + (kept == 1 ? "" : "s") +
                     " (fewer than retry_below_candidates = " + std::to_string(o.retry_below_candidates) +
                     "); a second look with free space at the object's foot (";
  if (!retry.failed.empty()) {
    note += std::to_string(foot_points) + " points asked) failed: " + retry.failed;
  } else {
    note += std::to_string(retry.foot_points) + " points; S1 again, S3 refitted on the same touches) kept " +
            std::to_string(retry.refitted_kept) +
            (retry.used() ? ": its candidates are used" : ": the first estimate's are kept");
  }
  Timings timings = r.timings;  // the first look's stages, the second's in "retry"
  timings.Add("retry", ms);
  if (retry.used()) {
    r = std::move(*second);
    r.notes.insert(r.notes.begin(), note);
  } else {
    r.notes.push_back(note);
  }
  r.timings = std::move(timings);
  r.retry = std::move(retry);
}

PlanResult Pipeline::CandidatesOn(Estimate estimate, const RunArgs& args) const {
  const Options& o = options_;
  const auto stage = [&](std::string_view name) {
    if (args.progress) args.progress(name);
  };
  PlanResult r;
  static_cast<Estimate&>(r) = std::move(estimate);
  const gpis::Model& model = *r.exploration.model;
  stage("S4 marching cubes");
  {
    ScopedTimer t(r.timings, "S4_mesh");
    meshing::MarchingCubes::Options mc = o.meshing;
    mc.vertex_variance = false;  // S4-S7 do not read it (the glb export computes it)
    if (o.cut_at_table && !mc.solid_above) mc.solid_above = Eigen::Vector4d(0.0, 0.0, 1.0, 0.0);
    r.mesh_W = meshing::MarchingCubes(mc).Run(model, args.pool).mesh;
    r.planning_mesh_W = meshing::Decimate(r.mesh_W, o.planning_max_faces);
  }
  MeshPlan planned = PlanOnMesh(r.planning_mesh_W, args);
  r.surface = std::move(planned.surface);
  r.skeleton = std::move(planned.skeleton);
  r.filter = std::move(planned.filter);
  r.notes.insert(r.notes.end(), planned.notes.begin(), planned.notes.end());
  for (const auto& [name, ms] : planned.timings.entries()) r.timings.Add(name, ms);
  return r;
}

MeshPlan Pipeline::PlanOnMesh(const TriangleMesh& mesh_W, const RunArgs& args) const {
  const Options& o = options_;
  const auto stage = [&](std::string_view name) {
    if (args.progress) args.progress(name);
  };
  MeshPlan r;
  // One trial for both planners; the table, z = 0 of W: hypotheses into it are dropped before closing (S5
  // still checks the approach).
  planning::GraspTrial::Options trial_options = o.trial;
  trial_options.obstacle_plane = Eigen::Vector4d(0.0, 0.0, 1.0, -o.filter.table_clearance_m);
  const planning::GraspTrial trial(hand_, mesh_W, trial_options);
  std::vector<Grasp> grasps;
  bool run_surface = o.use_surface_planner;
  if (o.use_skeleton_planner) {
    stage("S4 skeleton planner");
    ScopedTimer t(r.timings, "S4_skeleton");
    planning::SkeletonPlanner::Options so = o.skeleton;
    so.hypotheses = o.hypotheses;
    if (!so.reach) so.reach = o.filter;  // try only approaches S5 keeps
    try {
      r.skeleton = planning::SkeletonPlanner(hand_, so).Plan(trial, nullptr, args.pool);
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
    planning::SurfacePlanner::Options so = o.surface;
    so.hypotheses = o.hypotheses;
    so.seed = args.seed;
    if (!so.reach) so.reach = o.filter;  // sample only approaches S5 keeps
    r.surface = planning::SurfacePlanner(hand_, so).Plan(trial, args.pool);
    grasps.insert(grasps.end(), r.surface.grasps.begin(), r.surface.grasps.end());
  }
  stage("S5 filter");
  {
    ScopedTimer t(r.timings, "S5");
    r.filter = planning::GeometricFilter(hand_, o.filter).Run(grasps);
  }
  return r;
}

void Pipeline::ScoreAndRank(PlanResult& r, const ThreadPool* pool) const {
  r.grasps = r.filter.kept;
  std::vector<double> scores;
  {
    ScopedTimer t(r.timings, "S6");
    const scoring::ScoringContext context{*r.exploration.model, r.mesh_W, r.scene.object_W, r.contacts_W,
                                          pool};
    scores = scorer_->Score(r.grasps, context);
  }
  ScopedTimer t(r.timings, "S7");
  scoring::ApplyScoresAndRank(r.grasps, scores);
}

PlanResult Pipeline::Run(const PointCloud& scene_C, const RunArgs& args) const {
  PlanResult r = Candidates(scene_C, Perceive(scene_C, args), args);
  ScoreAndRank(r, args.pool);
  return r;
}

std::string PlanResult::NoGraspExplanation() const {
  if (!grasps.empty()) return "";
  std::ostringstream o;
  const std::size_t planned = surface.grasps.size() + skeleton.grasps.size();
  o << "no feasible grasp: S4 kept " << planned << " hypotheses (surface: " << surface.Report()
    << "; skeleton: " << skeleton.Report() << ")";
  if (planned == 0) {
    o << ". Loosen S4: a larger budget (--max_closings, --extra_closings, --max_attempts), a lower "
         "--min_quality, or another --hand";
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
  o << exploration.Report() << "\n";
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
  if (!mesh.has_scalar() && r.exploration.model && mesh.num_vertices() > 0) {
    Eigen::VectorXd variance;
    r.exploration.model->PredictBatch(mesh.vertices.cast<double>(), nullptr, nullptr, &variance);
    mesh.vertex_scalar = variance.cast<float>();
    mesh.scalar_name = "variance";
  }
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
