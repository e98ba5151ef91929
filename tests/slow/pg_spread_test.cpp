// Slow statistical checks (CTest label "slow": run in the normal CI build, left out of the sanitizer build,
// where they would take many minutes and check nothing memory-related that the fast tests do not).

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "test_meshes.hpp"
#include "vhgrasp/quality/grasp_quality.hpp"

namespace vhgrasp::quality {
namespace {

TEST(GraspEvaluatorStatistics, PgSpreadOverSeedsIsWhatBinomialSamplingPredicts) {
  // The five-finger power grasp of a 6 cm cylinder resting against the palm, perturbed in position by ±8 cm
  // (σ 2.7 cm): P_G is about 0.6, so the sampling spread is measurable. (At the ground truth's ±1 cm this
  // grasp scores 1.0 since the guarded approach and the contacts over the overlap: no spread to test.)
  const hand::HandModel hand =
      hand::HandModel::Load(std::filesystem::path(VHGRASP_DATA_DIR) / "hands" / "armar6.json");
  const Eigen::Vector3d centre(0, 0, 0.0305);
  const TriangleMesh mesh = testing::CylinderMeshX(0.03, 0.2, centre);
  const meshing::CollisionMesh object(mesh);
  const double lambda = TorqueScale(mesh, centre);
  const Eigen::Isometry3d tcp = Eigen::Isometry3d::Identity();
  constexpr int kSeeds = 10;
  constexpr int kN = 100;
  double sum = 0.0;
  double sum2 = 0.0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    GraspEvaluator::Options o;
    o.perturbations = kN;
    o.seed = static_cast<std::uint64_t>(seed);
    o.position_range_m = 0.08;
    const double p = GraspEvaluator(hand, object, centre, lambda, o).Evaluate(tcp).p_g;
    sum += p;
    sum2 += p * p;
  }
  const double mean = sum / kSeeds;
  const double stddev = std::sqrt(std::max(0.0, (sum2 - kSeeds * mean * mean) / (kSeeds - 1)));
  const double binomial = std::sqrt(mean * (1 - mean) / kN);
  std::cout << "[ info ] P_G over " << kSeeds << " seeds: mean " << mean << ", standard deviation " << stddev
            << "; binomial " << binomial << "\n";
  EXPECT_GT(mean, 0.05);
  EXPECT_LT(mean, 0.95);
  EXPECT_LE(stddev, 1.5 * binomial);
}

}  // namespace
}  // namespace vhgrasp::quality
