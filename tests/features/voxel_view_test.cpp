#include "vhgrasp/features/voxel_view.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/io/cloud_io.hpp"
#include "vhgrasp/perception/segmenter.hpp"

namespace vhgrasp::features {
namespace {

using testing::ExpectThrowWith;

/// The object of a scene in W, its GPIS and its observed points.
struct Scene {
  perception::SegmentedScene s;
  gpis::Model model;
  Eigen::Matrix3Xd observed;
};

Scene Load(const std::filesystem::path& path) {
  const auto input = io::ReadCloud(path);
  perception::SegmentedScene s = perception::Segmenter().Run(input.cloud);
  gpis::Model model = gpis::Gpis().Fit(s.reduced_W);
  const Eigen::Matrix3Xd observed = s.object_W.points.cast<double>();
  return {std::move(s), std::move(model), observed};
}

std::vector<Eigen::Isometry3d> GraspsAround(const Eigen::Vector3d& centre, int count, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<Eigen::Isometry3d> grasps;
  for (int i = 0; i < count; ++i) {
    Eigen::Isometry3d g = Eigen::Isometry3d::Identity();
    g.linear() = rng.UniformRotation().toRotationMatrix();
    g.translation() = centre + 0.05 * rng.Uniform() * rng.UnitVector();
    grasps.push_back(g);
  }
  return grasps;
}

/// Fraction of voxels where the fast and exact views agree as design §5 requires.
void ExpectFastMatchesExact(const Scene& sc, const char* what) {
  const Eigen::Vector3d o = sc.observed.rowwise().mean();
  const auto grasps = GraspsAround(o, 6, 3);
  VoxelView::Options exact_options;
  exact_options.fast = false;
  const VoxelView exact(sc.model, sc.observed, o, exact_options);
  const VoxelView fast(sc.model, sc.observed, o, VoxelView::Options{});
  std::vector<float> ve(grasps.size() * VoxelView::kFloatsPerView), vf(ve.size());
  std::vector<float> pe(grasps.size() * 12), pf(pe.size());
  exact.Compute(grasps, ve.data(), pe.data());
  fast.Compute(grasps, vf.data(), pf.data());
  EXPECT_EQ(pe, pf);
  constexpr int kPer = VoxelView::kFloatsPerView / 2;
  long ok0 = 0, ok1 = 0, total = 0, surface = 0;
  for (std::size_t g = 0; g < grasps.size(); ++g) {
    for (int i = 0; i < kPer; ++i) {
      const std::size_t a = g * VoxelView::kFloatsPerView + static_cast<std::size_t>(i);
      ok0 += std::abs(ve[a] - vf[a]) <= 0.02F;
      ok1 += std::abs(ve[a + kPer] - vf[a + kPer]) * 0.15F <= 0.001F;
      surface += std::abs(ve[a]) < 0.2F;
      ++total;
    }
  }
  std::printf(
      "[ info ] %s: channel 0 within 0.02 at %.3f %%, channel 1 within 1 mm at %.3f %% of %ld voxels (%ld "
      "near the surface)\n",
      what, 100.0 * ok0 / total, 100.0 * ok1 / total, total, surface);
  EXPECT_GE(ok0, 0.99 * total);
  EXPECT_GE(ok1, 0.99 * total);
  EXPECT_GT(surface, total / 100);  // the views do see the surface
}

TEST(VoxelView, FastPathAgreesWithTheExactOneOnTheSampleScene) {
  ExpectFastMatchesExact(Load(std::string(VHGRASP_DATA_DIR) + "/scenes/tabletop_box_cylinder.pcd"),
                         "sample scene");
}

TEST(VoxelView, FastPathAgreesWithTheExactOneOnARealScene) {
  const auto dir = testing::SharedData();
  if (dir.empty()) GTEST_SKIP() << "../shared/data not present: real-scene test skipped";
  ExpectFastMatchesExact(Load(dir / "scenes" / "mosd_test45.pcd"), "mosd_test45");
}

TEST(VoxelView, IndexingScalingAndPoseFollowTheDesign) {
  // One observed point at the origin; a GPIS fitted to a few points around it.
  PointCloud c;
  c.points.resize(3, 6);
  c.points << 0.03F, -0.03F, 0, 0, 0, 0,  //
      0, 0, 0.03F, -0.03F, 0, 0,          //
      0, 0, 0, 0, 0.03F, -0.03F;
  const gpis::Model model = gpis::Gpis().Fit(c);
  Eigen::Matrix3Xd observed = Eigen::Matrix3Xd::Zero(3, 1);
  const Eigen::Vector3d o(0.01, 0.02, 0.03);
  VoxelView::Options opt;
  opt.fast = false;
  const VoxelView view(model, observed, o, opt);
  Eigen::Isometry3d g = Eigen::Isometry3d::Identity();
  g.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  g.translation() = Eigen::Vector3d(0.02, -0.01, 0.05);
  std::vector<float> v(VoxelView::kFloatsPerView);
  std::array<float, 12> pose;
  view.Compute({g}, v.data(), pose.data());
  const double s = 0.30 / 32;
  for (const auto [d, h, w] : {std::array{0, 0, 0}, std::array{31, 0, 5}, std::array{3, 17, 29}}) {
    const Eigen::Vector3d centre = g * Eigen::Vector3d((w - 15.5) * s, (h - 15.5) * s, (d - 15.5) * s);
    EXPECT_TRUE(view.VoxelCentre(g, d, h, w).isApprox(centre, 1e-12));
    const std::size_t i = (static_cast<std::size_t>(d) * 32 + h) * 32 + w;
    EXPECT_NEAR(v[i], std::clamp(model.Mean(centre), -1.0, 1.0), 1e-6);
    EXPECT_NEAR(v[32768 + i], std::min(centre.norm(), 0.15) / 0.15, 1e-6);
  }
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 3; ++col)
      EXPECT_FLOAT_EQ(pose[static_cast<std::size_t>(4 * r + col)], g.linear()(r, col));
    EXPECT_FLOAT_EQ(pose[static_cast<std::size_t>(4 * r + 3)], g.translation()(r) - o(r));
  }
  ExpectThrowWith<InvalidArgument>([&] { VoxelView(model, Eigen::Matrix3Xd(3, 0), o, opt); },
                                   {"no observed surface point"});
  opt.side_m = -1;
  ExpectThrowWith<InvalidArgument>([&] { VoxelView(model, observed, o, opt); }, {"side_m = -1; must be > 0"});
}

}  // namespace
}  // namespace vhgrasp::features
