#pragma once
/// \file
/// Seeded random numbers that are reproducible across platforms, compilers and thread counts.

#include <Eigen/Geometry>
#include <array>
#include <cstdint>

namespace vhgrasp {

/// xoshiro256** (Blackman & Vigna 2018) seeded through SplitMix64, with its own uniform and normal
/// transforms, so the same seed gives the same numbers everywhere (std::*_distribution does not).
/// For parallel work give every work item its own stream: Rng(seed, item_index) is independent of which
/// thread runs the item, which keeps results identical for any thread count. Not thread-safe: one Rng per
/// thread.
class Rng {
 public:
  explicit Rng(std::uint64_t seed, std::uint64_t stream = 0);

  std::uint64_t NextU64();
  /// Uniform in [0, 1), 53 random bits.
  double Uniform();
  /// Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  /// Uniform integer in [lo, hi] (inclusive), without modulo bias.
  std::int64_t UniformInt(std::int64_t lo, std::int64_t hi);
  /// Normal(mean, stddev) by the Marsaglia polar method.
  double Normal(double mean = 0.0, double stddev = 1.0);
  /// A direction uniformly distributed on the unit sphere.
  Eigen::Vector3d UnitVector();
  /// A rotation uniformly distributed over SO(3) (Shoemake 1992).
  Eigen::Quaterniond UniformRotation();

 private:
  std::array<std::uint64_t, 4> s_;
  double spare_normal_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace vhgrasp
