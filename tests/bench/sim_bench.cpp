// Simulation benchmarks: a 640×480 depth frame of an object on a table, and one whole simulated scene
// (placement, frame, S1, S3 and k touches) as vhgrasp-sim runs it, without the error measurement.
// Run: build/bin/vhgrasp-bench --benchmark_filter=Sim --benchmark_repetitions=5
// --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include "vhgrasp/hand/hand_model.hpp"
#include "vhgrasp/pipeline/simulation.hpp"
#include "vhgrasp/sim/depth_camera.hpp"
#include "vhgrasp/sim/object_generator.hpp"
#include "vhgrasp/sim/scene_simulator.hpp"

namespace {

const vhgrasp::sim::SimObject& Drill() {
  static const vhgrasp::sim::SimObject object = vhgrasp::sim::ObjectLibrary().Prepare(
      vhgrasp::sim::ObjectGenerator().Generate(1, 0, vhgrasp::sim::ObjectKind::kDrill).mesh, "drill");
  return object;
}

void BM_SimRender640x480(benchmark::State& state) {
  const auto placed = vhgrasp::sim::TableScene().Place(Drill().mesh, 1);
  const std::vector<vhgrasp::TriangleMesh> meshes = {placed.mesh_S, vhgrasp::sim::TableTopMesh(1.2, 0.8)};
  vhgrasp::Rng rng(1);
  const Eigen::Isometry3d T_SC = vhgrasp::sim::CameraPlacement{}.Sample(Eigen::Vector3d(0, 0, 0.1), rng);
  const vhgrasp::ThreadPool pool(static_cast<int>(state.range(0)));
  const vhgrasp::sim::DepthCamera camera;
  std::size_t points = 0;
  for (auto _ : state) points = camera.Render(meshes, T_SC, 7, &pool).cloud_C.size();
  state.counters["points"] = static_cast<double>(points);
  state.counters["faces"] = static_cast<double>(placed.mesh_S.num_faces());
}
BENCHMARK(BM_SimRender640x480)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SimScene(benchmark::State& state) {
  // Render, S1, and k touches with the GPIS refitted after each, as vhgrasp-sim runs them.
  const vhgrasp::sim::SceneSimulator simulator;
  const vhgrasp::ThreadPool pool(static_cast<int>(state.range(1)));
  vhgrasp::pipeline::Pipeline::Options po;
  po.exploration.touches = static_cast<int>(state.range(0));
  static const vhgrasp::hand::HandModel hand =
      vhgrasp::hand::HandModel::Load(std::string(VHGRASP_DATA_DIR) + "/hands/armar6.json");
  const vhgrasp::pipeline::Pipeline pipeline(hand, po);
  vhgrasp::pipeline::SimulationOptions so;
  so.error_samples = 0;
  vhgrasp::pipeline::RunArgs args;
  args.pool = &pool;
  std::size_t touches = 0;
  for (auto _ : state)
    touches = vhgrasp::pipeline::PerceiveSimulatedScene(pipeline, simulator, Drill(), 3, so, args)
                  .contacts_C.size();
  state.counters["touches"] = static_cast<double>(touches);
}
BENCHMARK(BM_SimScene)
    ->Args({0, 2})
    ->Args({3, 2})
    ->Args({3, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
