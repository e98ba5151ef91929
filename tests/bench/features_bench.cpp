// Voxel views (S6 input) on the sample scene: the fast path's per-scene cache, then 100 grasps, fast and
// exact.
#include <benchmark/benchmark.h>

#include "vhgrasp/core/random.hpp"
#include "vhgrasp/features/voxel_view.hpp"
#include "vhgrasp/io/cloud_io.hpp"
#include "vhgrasp/perception/segmenter.hpp"

namespace {

struct Scene {
  vhgrasp::perception::SegmentedScene s;
  vhgrasp::gpis::Model model;
  Eigen::Matrix3Xd observed;
  Eigen::Vector3d o;
  std::vector<Eigen::Isometry3d> grasps;
};

const Scene& Get() {
  static const Scene scene = [] {
    const auto in =
        vhgrasp::io::ReadCloud(std::string(VHGRASP_DATA_DIR) + "/scenes/tabletop_box_cylinder.pcd");
    auto s = vhgrasp::perception::Segmenter().Run(in.cloud);
    auto model = vhgrasp::gpis::Gpis().Fit(s.reduced_W);
    const Eigen::Matrix3Xd observed = s.object_W.points.cast<double>();
    const Eigen::Vector3d o = observed.rowwise().mean();
    vhgrasp::Rng rng(1);
    std::vector<Eigen::Isometry3d> grasps;
    for (int i = 0; i < 100; ++i) {
      Eigen::Isometry3d g = Eigen::Isometry3d::Identity();
      g.linear() = rng.UniformRotation().toRotationMatrix();
      g.translation() = o + 0.05 * rng.Uniform() * rng.UnitVector();
      grasps.push_back(g);
    }
    return Scene{std::move(s), std::move(model), observed, o, std::move(grasps)};
  }();
  return scene;
}

void BM_VoxelViewCache(benchmark::State& state) {
  const Scene& sc = Get();
  const vhgrasp::ThreadPool pool(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    benchmark::DoNotOptimize(vhgrasp::features::VoxelView(sc.model, sc.observed, sc.o, {}, &pool));
  }
}
BENCHMARK(BM_VoxelViewCache)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void BM_VoxelViews100(benchmark::State& state) {
  const Scene& sc = Get();
  vhgrasp::features::VoxelView::Options o;
  o.fast = state.range(0) == 1;
  const vhgrasp::ThreadPool pool(static_cast<int>(state.range(1)));
  const vhgrasp::features::VoxelView view(sc.model, sc.observed, sc.o, o, &pool);
  std::vector<float> voxels(sc.grasps.size() * vhgrasp::features::VoxelView::kFloatsPerView);
  std::vector<float> pose(sc.grasps.size() * 12);
  for (auto _ : state) view.Compute(sc.grasps, voxels.data(), pose.data(), &pool);
  state.counters["views_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * 100, benchmark::Counter::kIsRate);
  state.SetLabel(o.fast ? "fast" : "exact");
}
BENCHMARK(BM_VoxelViews100)
    ->ArgsProduct({{1, 0}, {1, 2}})
    ->ArgNames({"fast", "threads"})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
