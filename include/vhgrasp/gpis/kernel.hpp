#pragma once
/// \file
/// Stationary radial covariance kernels of the GPIS with their value/gradient covariance blocks (design §5).

#include <Eigen/Core>
#include <string_view>

namespace vhgrasp::gpis {

enum class KernelType { kThinPlate, kSquaredExponential, kMatern52 };
std::string_view ToString(KernelType type);
/// Parses "thin_plate", "se" or "matern52"; throws InvalidArgument otherwise.
KernelType ParseKernelType(std::string_view text);

/// A radial kernel k(r), r = ‖x‖, x = a − b, written through two radial functions so that every block is
/// exact at r = 0 as well:
///   ∂k/∂x = g1(r)·x,   ∂²k/∂x∂xᵀ = g1(r)·I + g2(r)·x·xᵀ,
/// with g1 = k'(r)/r and g2 = (k''(r) − k'(r)/r)/r². The covariances of f and its gradient then are
///   cov(f(a), f(b)) = k,  cov(∂f(a)/∂a, f(b)) = g1·x,  cov(f(a), ∂f(b)/∂b) = −g1·x,
///   cov(∂f(a)/∂a, ∂f(b)/∂bᵀ) = −(g1·I + g2·x·xᵀ).
/// Kernels:
///   thin plate (Williams & Fitzgibbon 2006): k = 2r³ − 3Rr² + R³ for r ≤ R (0 beyond; valid only up to R),
///     g1 = 6(r − R), g2 = 6/r (g2·xxᵀ → 0 as r → 0), so the gradient variance at r = 0 is 6R·I;
///   squared exponential: k = σ² exp(−r²/2ℓ²), g1 = −k/ℓ², g2 = k/ℓ⁴;
///   Matérn 5/2 (a = √5/ℓ): k = σ²(1 + ar + a²r²/3)e^{−ar}, g1 = −(σ²a²/3)(1 + ar)e^{−ar}, g2 =
///   (σ²a⁴/3)e^{−ar}.
/// Immutable; safe to share between threads.
class Kernel {
 public:
  /// length_m: ℓ for SE and Matérn, R for the thin plate [m]; signal_variance: σ² (the thin plate ignores
  /// it).
  Kernel(KernelType type, double length_m, double signal_variance = 1.0);

  KernelType type() const { return type_; }
  double length_m() const { return length_; }
  double signal_variance() const { return sigma2_; }

  /// k(‖x‖).
  double Value(const Eigen::Vector3d& x) const;
  /// ∂k/∂x.
  Eigen::Vector3d Gradient(const Eigen::Vector3d& x) const;
  /// ∂²k/∂x∂xᵀ.
  Eigen::Matrix3d Hessian(const Eigen::Vector3d& x) const;
  /// k, g1 and g2 at r (g2 is 0 at r = 0, where its term vanishes).
  void Radial(double r, double& k, double& g1, double& g2) const;

 private:
  KernelType type_;
  double length_;
  double sigma2_;
};

}  // namespace vhgrasp::gpis
