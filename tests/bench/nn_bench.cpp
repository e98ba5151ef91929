// The S6 engine on the design §5 network: grasps per second and GFLOP/s (141 MFLOP per grasp).
#include <benchmark/benchmark.h>

#include "../nn/design_network.hpp"

namespace {

void BM_NetworkForward(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  const vhgrasp::ThreadPool pool(static_cast<int>(state.range(1)));
  static const vhgrasp::nn::Network net = vhgrasp::testing::DesignNetwork(1);
  vhgrasp::Rng rng(3);
  const vhgrasp::nn::Tensor voxels = vhgrasp::testing::RandomTensor({batch, 2, 32, 32, 32}, rng);
  const vhgrasp::nn::Tensor pose = vhgrasp::testing::RandomTensor({batch, 12}, rng);
  vhgrasp::nn::Workspace ws;
  vhgrasp::nn::Tensor out;
  vhgrasp::nn::Network::RunOptions o;
  o.pool = &pool;
  net.Run({&voxels, &pose}, out, ws, o);  // warm the workspace
  for (auto _ : state) {
    net.Run({&voxels, &pose}, out, ws, o);
    benchmark::DoNotOptimize(out.data());
  }
  const double grasps = static_cast<double>(state.iterations()) * batch;
  state.counters["grasps_per_s"] = benchmark::Counter(grasps, benchmark::Counter::kIsRate);
  state.counters["GFLOPs"] = benchmark::Counter(grasps * 2.0 * static_cast<double>(net.MultiplyAdds()) * 1e-9,
                                                benchmark::Counter::kIsRate);
  state.SetLabel(std::string(vhgrasp::nn::SimdLevel()));
}
BENCHMARK(BM_NetworkForward)
    ->ArgsProduct({{1, 8, 64, 256}, {1, 2}})
    ->ArgNames({"batch", "threads"})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

namespace {
// Each layer of the design network alone (fast kernels, batch 8, one thread): where the time goes.
void BM_DesignLayer(benchmark::State& state) {
  static const vhgrasp::nn::Network net = vhgrasp::testing::DesignNetwork(1);
  const auto& layer = net.layers()[static_cast<std::size_t>(state.range(0))];
  vhgrasp::Rng rng(4);
  std::vector<vhgrasp::nn::Tensor> inputs;
  for (const auto& name : layer.inputs) {
    std::vector<int> shape;
    for (const auto& in : net.inputs()) {
      if (in.name == name) shape = in.shape;
    }
    for (const auto& l : net.layers()) {
      if (l.name == name) shape = l.output_shape;
    }
    shape.insert(shape.begin(), 8);
    inputs.push_back(vhgrasp::testing::RandomTensor(shape, rng));
  }
  std::vector<const vhgrasp::nn::Tensor*> args;
  for (const auto& t : inputs) args.push_back(&t);
  vhgrasp::nn::Tensor out;
  for (auto _ : state) vhgrasp::nn::RunLayer(layer, args, out, vhgrasp::nn::Path::kFast);
  state.SetLabel(layer.name);
}
BENCHMARK(BM_DesignLayer)->DenseRange(0, 17)->Unit(benchmark::kMicrosecond);
}  // namespace
