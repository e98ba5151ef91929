// S1 benchmarks: the segmenter on a full 640×480 frame (307 200 points).
// Run: build/bin/vhgrasp-bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <filesystem>

#include "vhgrasp/io/cloud_io.hpp"
#include "vhgrasp/perception/segmenter.hpp"
#include "vhgrasp/sim/primitive_scene.hpp"

namespace {

/// The sample scene rendered at 640×480 with 2 mm depth noise and 1 % outliers: every pixel hits.
const vhgrasp::PointCloud& SyntheticFrame() {
  static const vhgrasp::PointCloud cloud = [] {
    vhgrasp::sim::PrimitiveScene::RenderOptions r;
    r.depth_noise_m = 0.002;
    r.outlier_fraction = 0.01;
    return vhgrasp::sim::PrimitiveScene::TableTop().Render(r).cloud_C;
  }();
  return cloud;
}

/// Arguments: segmentation (0 Euclidean, 1 LCCP: the default) and free-space sampling (0 off, 1 on: the
/// default).
vhgrasp::perception::Segmenter::Options OptionsOf(const benchmark::State& state) {
  vhgrasp::perception::Segmenter::Options o;
  o.segmentation = state.range(0) == 0 ? vhgrasp::perception::Segmentation::kEuclidean
                                       : vhgrasp::perception::Segmentation::kLccp;
  if (state.range(1) == 0) o.free_space_points = 0;
  return o;
}

void BM_SegmentSynthetic640x480(benchmark::State& state) {
  const auto& cloud = SyntheticFrame();
  const vhgrasp::perception::Segmenter segmenter(OptionsOf(state));
  for (auto _ : state) benchmark::DoNotOptimize(segmenter.Run(cloud));
  state.counters["points"] = static_cast<double>(cloud.size());
}
BENCHMARK(BM_SegmentSynthetic640x480)
    ->ArgNames({"lccp", "free_space"})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond);

void BM_SegmentRealScene(benchmark::State& state, const char* name) {
  const std::filesystem::path path = std::filesystem::path(VHGRASP_SHARED_DATA_DIR) / "scenes" / name;
  if (!std::filesystem::exists(path)) {
    state.SkipWithError("../shared/data/scenes not present");
    return;
  }
  const auto cloud = vhgrasp::io::ReadCloud(path).cloud;
  const vhgrasp::perception::Segmenter segmenter(OptionsOf(state));
  for (auto _ : state) benchmark::DoNotOptimize(segmenter.Run(cloud));
  state.counters["points"] = static_cast<double>(cloud.size());
}
BENCHMARK_CAPTURE(BM_SegmentRealScene, mosd_test45, "mosd_test45.pcd")
    ->ArgNames({"lccp", "free_space"})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SegmentRealScene, pcl_grabber, "pcl_grabber_frame_20121214T142255.814212.pcd")
    ->ArgNames({"lccp", "free_space"})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond);

void BM_ReadPcdBinaryCompressed(benchmark::State& state) {
  const auto path = std::filesystem::temp_directory_path() / "vhgrasp_bench_frame.pcd";
  vhgrasp::io::WriteCloud(path, SyntheticFrame(), vhgrasp::io::PcdEncoding::kBinaryCompressed);
  for (auto _ : state) benchmark::DoNotOptimize(vhgrasp::io::ReadCloud(path));
  std::filesystem::remove(path);
}
BENCHMARK(BM_ReadPcdBinaryCompressed)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
