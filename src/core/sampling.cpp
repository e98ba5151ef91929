#include "vhgrasp/core/sampling.hpp"

#include <algorithm>
#include <limits>

namespace vhgrasp {

std::vector<int> FarthestPointSample(const Eigen::Matrix3Xf& points, int count) {
  const auto n = points.cols();
  std::vector<int> chosen;
  if (n == 0 || count <= 0) return chosen;
  const Eigen::Vector3f centroid = points.rowwise().mean();
  Eigen::Index first = 0;
  (points.colwise() - centroid).colwise().squaredNorm().maxCoeff(&first);
  Eigen::VectorXf nearest = Eigen::VectorXf::Constant(n, std::numeric_limits<float>::infinity());
  Eigen::Index next = first;
  const auto wanted = std::min<Eigen::Index>(count, n);
  while (static_cast<Eigen::Index>(chosen.size()) < wanted) {
    chosen.push_back(static_cast<int>(next));
    nearest = nearest.cwiseMin((points.colwise() - points.col(next)).colwise().squaredNorm().transpose());
    nearest.maxCoeff(&next);
  }
  return chosen;
}

}  // namespace vhgrasp
