// S3/S4 benchmarks: GPIS fit, batched prediction and meshing.
// Run: build/bin/vhgrasp-bench --benchmark_filter='Gpis|Mesh' --benchmark_repetitions=5

#include <benchmark/benchmark.h>

#include "vhgrasp/core/random.hpp"
#include "vhgrasp/gpis/gpis.hpp"
#include "vhgrasp/meshing/marching_cubes.hpp"

namespace {

/// n points with normals on the front half (x < 0) of a 5 cm sphere, and touches on its back.
vhgrasp::PointCloud FrontHalf(int n) {
  vhgrasp::Rng rng(1);
  vhgrasp::PointCloud cloud;
  cloud.points.resize(3, n);
  cloud.normals.resize(3, n);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d u = rng.UnitVector();
    if (u.x() > 0) u.x() = -u.x();
    cloud.points.col(i) = (0.05 * u).cast<float>();
    cloud.normals.col(i) = u.cast<float>();
  }
  return cloud;
}

std::vector<vhgrasp::Contact> BackTouches(int n) {
  std::vector<vhgrasp::Contact> touches(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * EIGEN_PI * i / n;
    touches[static_cast<std::size_t>(i)].point =
        0.05 * Eigen::Vector3d(0.8, 0.6 * std::cos(a), 0.6 * std::sin(a));
  }
  return touches;
}

void BM_GpisFit(benchmark::State& state) {
  const auto cloud = FrontHalf(static_cast<int>(state.range(0)));
  const auto touches = BackTouches(5);
  const vhgrasp::gpis::Gpis gpis;
  int rows = 0;
  for (auto _ : state) {
    const auto model = gpis.Fit(cloud, touches);
    rows = model.report().rows;
    benchmark::DoNotOptimize(model);
  }
  state.counters["rows"] = rows;
}
BENCHMARK(BM_GpisFit)->Arg(100)->Arg(400)->Arg(1000)->Unit(benchmark::kMillisecond);

void BM_GpisPredictBatch(benchmark::State& state) {
  const auto model = vhgrasp::gpis::Gpis().Fit(FrontHalf(100), BackTouches(5));
  vhgrasp::Rng rng(2);
  Eigen::Matrix3Xd x(3, 32768);  // one 32³ voxel view
  for (Eigen::Index i = 0; i < x.cols(); ++i) x.col(i) = rng.Uniform(0.0, 0.25) * rng.UnitVector();
  Eigen::VectorXd mean;
  Eigen::VectorXd variance;
  const vhgrasp::ThreadPool pool(static_cast<int>(state.range(0)));
  for (auto _ : state) model.PredictBatch(x, &mean, nullptr, &variance, &pool);
  state.SetItemsProcessed(state.iterations() * x.cols());
}
BENCHMARK(BM_GpisPredictBatch)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_GpisPredictMeanOnly(benchmark::State& state) {
  const auto model = vhgrasp::gpis::Gpis().Fit(FrontHalf(100), BackTouches(5));
  vhgrasp::Rng rng(2);
  Eigen::Matrix3Xd x(3, 32768);
  for (Eigen::Index i = 0; i < x.cols(); ++i) x.col(i) = rng.Uniform(0.0, 0.25) * rng.UnitVector();
  Eigen::VectorXd mean;
  for (auto _ : state) model.PredictBatch(x, &mean, nullptr, nullptr);
  state.SetItemsProcessed(state.iterations() * x.cols());
}
BENCHMARK(BM_GpisPredictMeanOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MeshGpis5mm(benchmark::State& state) {
  const auto model = vhgrasp::gpis::Gpis().Fit(FrontHalf(100), BackTouches(5));
  const vhgrasp::ThreadPool pool(static_cast<int>(state.range(0)));
  const vhgrasp::meshing::MarchingCubes mc;
  long long faces = 0;
  for (auto _ : state) {
    const auto result = mc.Run(model, &pool);
    faces = result.mesh.num_faces();
    benchmark::DoNotOptimize(result);
  }
  state.counters["faces"] = static_cast<double>(faces);
}
BENCHMARK(BM_MeshGpis5mm)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
