#include "vhgrasp/gpis/kernel.hpp"

#include <cmath>
#include <string>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp::gpis {

std::string_view ToString(KernelType type) {
  switch (type) {
    case KernelType::kThinPlate:
      return "thin_plate";
    case KernelType::kSquaredExponential:
      return "se";
    case KernelType::kMatern52:
      return "matern52";
  }
  return "unknown";
}

KernelType ParseKernelType(std::string_view text) {
  for (auto t : {KernelType::kThinPlate, KernelType::kSquaredExponential, KernelType::kMatern52}) {
    if (text == ToString(t)) return t;
  }
  throw InvalidArgument("kernel '" + std::string(text) + "': expected thin_plate, se or matern52");
}

Kernel::Kernel(KernelType type, double length_m, double signal_variance)
    : type_(type), length_(length_m), sigma2_(signal_variance) {
  if (!(length_m > 0.0) || !std::isfinite(length_m)) {
    throw InvalidArgument("Kernel: length_m = " + FormatValue(length_m) + "; must be > 0");
  }
  if (!(signal_variance > 0.0) || !std::isfinite(signal_variance)) {
    throw InvalidArgument("Kernel: signal_variance = " + FormatValue(signal_variance) + "; must be > 0");
  }
}

void Kernel::Radial(double r, double& k, double& g1, double& g2) const {
  switch (type_) {
    case KernelType::kThinPlate: {
      const double R = length_;
      if (r >= R) {  // the kernel and its derivatives vanish at R and stay 0 beyond
        k = g1 = g2 = 0.0;
        return;
      }
      k = 2.0 * r * r * r - 3.0 * R * r * r + R * R * R;
      g1 = 6.0 * (r - R);
      g2 = r > 0.0 ? 6.0 / r : 0.0;
      return;
    }
    case KernelType::kSquaredExponential: {
      const double l2 = length_ * length_;
      k = sigma2_ * std::exp(-0.5 * r * r / l2);
      g1 = -k / l2;
      g2 = k / (l2 * l2);
      return;
    }
    case KernelType::kMatern52: {
      const double a = std::sqrt(5.0) / length_;
      const double e = std::exp(-a * r);
      k = sigma2_ * (1.0 + a * r + a * a * r * r / 3.0) * e;
      g1 = -(sigma2_ * a * a / 3.0) * (1.0 + a * r) * e;
      g2 = (sigma2_ * a * a * a * a / 3.0) * e;
      return;
    }
  }
}

double Kernel::Value(const Eigen::Vector3d& x) const {
  double k = 0.0;
  double g1 = 0.0;
  double g2 = 0.0;
  Radial(x.norm(), k, g1, g2);
  return k;
}

Eigen::Vector3d Kernel::Gradient(const Eigen::Vector3d& x) const {
  double k = 0.0;
  double g1 = 0.0;
  double g2 = 0.0;
  Radial(x.norm(), k, g1, g2);
  return g1 * x;
}

Eigen::Matrix3d Kernel::Hessian(const Eigen::Vector3d& x) const {
  double k = 0.0;
  double g1 = 0.0;
  double g2 = 0.0;
  Radial(x.norm(), k, g1, g2);
  return g1 * Eigen::Matrix3d::Identity() + g2 * x * x.transpose();
}

}  // namespace vhgrasp::gpis
