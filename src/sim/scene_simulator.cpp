#include "vhgrasp/sim/scene_simulator.hpp"

#include <sstream>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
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
}

SceneSimulator::SceneSimulator() : SceneSimulator(Options{}) {}
SceneSimulator::SceneSimulator(Options options) : options_(std::move(options)) { options_.Validate(); }

Eigen::Isometry3d SimulatedScene::T_C_object() const { return T_SC.inverse() * placed.T_S_object; }

SimulatedScene SceneSimulator::Run(const SimObject& object, std::uint64_t seed,
                                   const ThreadPool* pool) const {
  const Options& o = options_;
  SimulatedScene s;
  s.object_name = object.name;
  // The largest scale the options allow decides, so that a runaway scale_max fails for every seed, up front.
  const double largest_m = object.extent_m.maxCoeff() * o.table.scale_max;
  if (!(largest_m <= TableScene::kMaxObjectSideM)) {
    throw InvalidArgument("SceneSimulator: " + object.name + " (" + FormatValue(object.extent_m.maxCoeff()) +
                          " m) would be " + FormatValue(largest_m) + " m across at scale " +
                          FormatValue(o.table.scale_max) +
                          " (TableScene::Options::scale_max); a table scene takes "
                          "objects up to " +
                          FormatValue(TableScene::kMaxObjectSideM) + " m");
  }
  {
    ScopedTimer t(s.timings, "place");
    try {
      s.placed = TableScene(o.table).Place(object.mesh, Rng(seed, 0).NextU64());
    } catch (const InvalidArgument& e) {
      // The options were checked when this simulator was made: what Place refuses now is the mesh itself
      // (a flat convex hull, a sheet), an input error of the file it came from.
      if (object.source.empty()) throw;
      throw FormatError(object.source, "", e.what());
    }
  }
  const Eigen::Vector3d target_S =
      0.5 * (s.placed.mesh_S.vertices.rowwise().minCoeff() + s.placed.mesh_S.vertices.rowwise().maxCoeff())
                .cast<double>();
  Rng camera_rng(seed, 1);
  s.T_SC = o.camera_placement.Sample(target_S, camera_rng);
  {
    ScopedTimer t(s.timings, "render");
    const std::vector<TriangleMesh> meshes = {s.placed.mesh_S,
                                              TableTopMesh(o.table_size_x_m, o.table_size_y_m)};
    s.frame = DepthCamera(o.camera).Render(meshes, s.T_SC, Rng(seed, 2).NextU64(), pool);
  }
  const Eigen::Isometry3d T_CS = s.T_SC.inverse();
  s.truth_C = s.placed.mesh_S;
  s.truth_C.vertices = (T_CS * s.placed.mesh_S.vertices.cast<double>()).cast<float>();
  // The table is z = 0 of S, its normal +z.
  const Eigen::Vector3d up_C = T_CS.linear() * Eigen::Vector3d::UnitZ();
  s.table_C << up_C, -up_C.dot(T_CS.translation());
  return s;
}

TouchSimulator SceneTouchSimulator(const SimulatedScene& scene, TouchSimulator::Options options) {
  options.table_plane = scene.table_C;
  return TouchSimulator(scene.truth_C, options);
}

EstimateErrorMeter::EstimateErrorMeter(const SimulatedScene& s, int samples, std::uint64_t seed) {
  if (samples < 1 || samples > 10'000'000) {
    throw InvalidArgument("EstimateErrorMeter: samples = " + std::to_string(samples) +
                          "; must be in [1, 10000000]");
  }
  const SurfaceSamples surface = SampleSurface(s.placed.mesh_S, samples, seed);
  const Eigen::Vector3d camera_S = s.T_SC.translation();
  std::vector<Eigen::Index> unseen, all;
  for (Eigen::Index i = 0; i < surface.points.cols(); ++i) {
    if (surface.points(2, i) < 0.005) continue;  // the part resting on the table
    all.push_back(i);
    if (surface.normals.col(i).dot(camera_S - surface.points.col(i)) < 0.0) unseen.push_back(i);
  }
  const Eigen::Isometry3d T_CS = s.T_SC.inverse();
  unseen_C_ = T_CS * surface.points(Eigen::all, unseen);
  all_C_ = T_CS * surface.points(Eigen::all, all);
  true_volume_m3_ = std::abs(meshing::SignedVolume(s.placed.mesh_S));
}

EstimateError EstimateErrorMeter::Measure(int touches, const TriangleMesh& mesh_W,
                                          const Eigen::Isometry3d& T_CW) const {
  const Eigen::Isometry3d T_WC = T_CW.inverse();
  EstimateError e;
  e.touches = touches;
  e.unseen_mean_m = DistanceToMesh(T_WC * unseen_C_, mesh_W).mean_m;
  e.all_mean_m = DistanceToMesh(T_WC * all_C_, mesh_W).mean_m;
  if (true_volume_m3_ > 0.0) e.volume_ratio = std::abs(meshing::SignedVolume(mesh_W)) / true_volume_m3_;
  return e;
}

std::string SimulatedScene::Report() const {
  std::ostringstream o;
  o.precision(4);
  o << object_name << ": " << placed.Report() << "; camera " << T_SC.translation().norm()
    << " m from the table origin; " << frame.cloud_C.size() << " points rendered in " << frame.render_ms
    << " ms (" << frame.dropped_grazing << " dropped at grazing angles, " << frame.out_of_range
    << " out of range)";
  return o.str();
}

}  // namespace vhgrasp::sim
