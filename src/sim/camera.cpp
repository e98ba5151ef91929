#include "vhgrasp/sim/camera.hpp"

#include <cmath>
#include <string>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp::sim {

void PinholeCamera::Validate() const {
  if (width <= 0 || height <= 0 || width > kMaxSidePx || height > kMaxSidePx) {
    throw InvalidArgument("PinholeCamera: width × height = " + std::to_string(width) + " × " +
                          std::to_string(height) + "; both must be in [1, " + std::to_string(kMaxSidePx) +
                          "] (PinholeCamera::kMaxSidePx)");
  }
  if (!(fx > 0.0) || !(fy > 0.0) || !std::isfinite(fx) || !std::isfinite(fy)) {
    throw InvalidArgument("PinholeCamera: fx, fy = " + FormatValue(fx) + ", " + FormatValue(fy) +
                          "; both must be finite and > 0");
  }
  if (!(cx >= 0.0 && cx <= width) || !(cy >= 0.0 && cy <= height)) {
    throw InvalidArgument("PinholeCamera: principal point cx, cy = " + FormatValue(cx) + ", " +
                          FormatValue(cy) + "; must lie in the " + std::to_string(width) + " × " +
                          std::to_string(height) + " image");
  }
  if (!(min_range_m >= 0.0) || !(max_range_m > min_range_m) || !std::isfinite(max_range_m)) {
    throw InvalidArgument("PinholeCamera: need 0 <= min_range_m < max_range_m; got " +
                          FormatValue(min_range_m) + ", " + FormatValue(max_range_m));
  }
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& position_W, const Eigen::Vector3d& target_W) {
  const Eigen::Vector3d forward = target_W - position_W;
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ());
  if (forward.norm() < 1e-9 || right.norm() < 1e-9 * forward.norm()) {
    throw InvalidArgument("LookAt: the view direction must be non-zero and not vertical");
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(2) = forward.normalized();
  T.linear().col(0) = right.normalized();
  T.linear().col(1) = T.linear().col(2).cross(T.linear().col(0));
  T.translation() = position_W;
  return T;
}

}  // namespace vhgrasp::sim
