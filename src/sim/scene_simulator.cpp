#include "vhgrasp/sim/scene_simulator.hpp"

#include <sstream>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/sim/surface_error.hpp"

namespace vhgrasp::sim {

void SceneSimulator::Options::Validate() const {
  table.Validate();
  camera_placement.Validate();
  camera.Validate();
  if (!(table_size_x_m > 0.0) || !(table_size_y_m > 0.0)) {
    throw InvalidArgument("SceneSimulator::Options: table_size_x_m and table_size_y_m must be > 0; got " +
                          FormatValue(table_size_x_m) + ", " + FormatValue(table_size_y_m));
  }
  segmenter.Validate();
  exploration.Validate();
  touch.Validate();
  if (error_samples < 0) {
    throw InvalidArgument("SceneSimulator::Options::error_samples = " + std::to_string(error_samples) +
                          "; must be >= 0");
  }
  if (threads < 0) throw InvalidArgument("SceneSimulator::Options::threads must be >= 0");
}

SceneSimulator::SceneSimulator() : SceneSimulator(Options{}) {}
SceneSimulator::SceneSimulator(Options options) : options_(std::move(options)) {
  options_.camera.threads = options_.threads;
  options_.exploration.meshing.threads = options_.threads;
  options_.Validate();
}

Eigen::Isometry3d SimulatedScene::T_C_object() const { return T_S_C.inverse() * placed.T_S_object; }

SimulatedScene SceneSimulator::Run(const SimObject& object, std::uint64_t seed) const {
  const Options& o = options_;
  SimulatedScene s;
  s.object_name = object.name;
  {
    ScopedTimer t(s.timings, "place");
    s.placed = TableScene(o.table).Place(object.mesh, Rng(seed, 0).NextU64());
  }
  const Eigen::Vector3d target_S =
      0.5 * (s.placed.mesh_S.vertices.rowwise().minCoeff() + s.placed.mesh_S.vertices.rowwise().maxCoeff())
                .cast<double>();
  Rng camera_rng(seed, 1);
  s.T_S_C = o.camera_placement.Sample(target_S, camera_rng);
  {
    ScopedTimer t(s.timings, "render");
    const std::vector<TriangleMesh> meshes = {s.placed.mesh_S,
                                              TableTopMesh(o.table_size_x_m, o.table_size_y_m)};
    s.frame = DepthCamera(o.camera).Render(meshes, s.T_S_C, Rng(seed, 2).NextU64());
  }
  {
    ScopedTimer t(s.timings, "S1");
    s.segmented = perception::Segmenter(o.segmenter).Run(s.frame.cloud_C);
  }
  const Eigen::Isometry3d T_WC = s.segmented.T_CW.inverse();
  const Eigen::Isometry3d T_WS = T_WC * s.T_S_C.inverse();
  TriangleMesh truth_W = s.placed.mesh_S;
  truth_W.vertices = (T_WS * s.placed.mesh_S.vertices.cast<double>()).cast<float>();
  const Eigen::Vector3d up_W = T_WS.linear() * Eigen::Vector3d::UnitZ();
  TouchSimulator::Options touch = o.touch;
  touch.table_plane = Eigen::Vector4d(up_W.x(), up_W.y(), up_W.z(), -up_W.dot(T_WS.translation()));
  const TouchSimulator simulator(truth_W, touch);

  // The true surface above the table, and its part the camera faces away from, in W.
  Eigen::Matrix3Xd unseen_W, all_W;
  if (o.error_samples > 0) {
    const SurfaceSamples samples = SampleSurface(s.placed.mesh_S, o.error_samples, seed);
    const Eigen::Vector3d camera_S = s.T_S_C.translation();
    std::vector<Eigen::Index> unseen, all;
    for (Eigen::Index i = 0; i < samples.points.cols(); ++i) {
      if (samples.points(2, i) < 0.005) continue;
      all.push_back(i);
      if (samples.normals.col(i).dot(camera_S - samples.points.col(i)) < 0.0) unseen.push_back(i);
    }
    unseen_W = T_WS * samples.points(Eigen::all, unseen);
    all_W = T_WS * samples.points(Eigen::all, all);
  }
  exploration::TouchExplorer::Options explore = o.exploration;
  if (o.error_samples > 0) {
    explore.on_fit = [&](int touches, const gpis::Model&, const TriangleMesh& mesh) {
      ScopedTimer t(s.timings, "error");
      EstimateError e;
      e.touches = touches;
      e.unseen_mean_m = DistanceToMesh(unseen_W, mesh).mean_m;
      e.all_mean_m = DistanceToMesh(all_W, mesh).mean_m;
      s.errors.push_back(e);
    };
  }
  {
    ScopedTimer t(s.timings, "S2_S3");
    s.exploration = exploration::TouchExplorer(explore).Run(
        s.segmented.reduced_W, s.segmented.object_W, T_WC.translation(), Eigen::Vector4d(0, 0, 1, 0), {},
        [&](const exploration::TouchTarget& target) {
          s.touch_outcomes.push_back(simulator.Touch(target));
          const TouchOutcome& t = s.touch_outcomes.back();
          return t.result == TouchResult::kTouched ? std::optional<Contact>(t.contact) : std::nullopt;
        });
  }
  // The error measurements ran inside the exploration: report them apart.
  s.timings.Add("S2_S3", -s.timings.Get("error"));
  const Eigen::Isometry3d& T_CW = s.segmented.T_CW;
  for (const exploration::TouchAttempt& a : s.exploration.attempts) {
    if (!a.contact) continue;
    Contact c = *a.contact;
    c.point = T_CW * c.point;
    if (c.normal && o.keep_true_normals) {
      c.normal = T_CW.linear() * *c.normal;
    } else {
      c.normal.reset();
    }
    s.contacts_C.push_back(c);
  }
  return s;
}

std::string SimulatedScene::Report() const {
  std::ostringstream o;
  o.precision(4);
  o << object_name << ": " << placed.Report() << "; camera " << T_S_C.translation().norm()
    << " m from the table "
    << "origin; " << frame.cloud_C.size() << " points rendered in " << frame.render_ms << " ms ("
    << frame.dropped_grazing << " dropped at grazing angles, " << frame.out_of_range
    << " out of range); S1 kept " << segmented.object_W.size() << " object points; " << exploration.Report();
  for (const EstimateError& e : errors) {
    o << "; after " << e.touches << " touch(es): unseen side " << e.unseen_mean_m * 1000.0 << " mm, whole "
      << e.all_mean_m * 1000.0 << " mm from the estimate";
  }
  return o.str();
}

}  // namespace vhgrasp::sim
