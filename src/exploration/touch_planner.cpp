#include "vhgrasp/exploration/touch_planner.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp::exploration {

void TouchPlanner::Options::Validate() const {
  if (max_targets < 1) {
    throw InvalidArgument("TouchPlanner::Options::max_targets = " + std::to_string(max_targets) +
                          "; must be >= 1");
  }
  if (!(min_observed_distance_m >= 0.0)) {
    throw InvalidArgument("TouchPlanner::Options::min_observed_distance_m = " +
                          FormatValue(min_observed_distance_m) + "; must be >= 0");
  }
  if (!(min_separation_m >= 0.0)) {
    throw InvalidArgument("TouchPlanner::Options::min_separation_m = " + FormatValue(min_separation_m) +
                          "; must be >= 0");
  }
  if (!std::isfinite(min_height_m)) {
    throw InvalidArgument("TouchPlanner::Options::min_height_m = " + FormatValue(min_height_m) +
                          "; must be finite");
  }
  if (!(max_downward_normal_deg >= 0.0 && max_downward_normal_deg <= 90.0)) {
    throw InvalidArgument("TouchPlanner::Options::max_downward_normal_deg = " +
                          FormatValue(max_downward_normal_deg) + "; must be in [0, 90]");
  }
}

TouchPlanner::TouchPlanner() : TouchPlanner(Options{}) {}
TouchPlanner::TouchPlanner(Options options) : options_(options) { options_.Validate(); }

std::vector<TouchTarget> TouchPlanner::Plan(const gpis::Model& model, const TriangleMesh& surface,
                                            const PointCloud& observed, const std::vector<Contact>& touches,
                                            const Eigen::Vector3d& sensor_origin,
                                            const std::optional<Eigen::Vector4d>& table_plane) const {
  const Options& o = options_;
  const Eigen::Index V = surface.num_vertices();
  if (V == 0) return {};
  const Eigen::Matrix3Xd x = surface.vertices.cast<double>();
  Eigen::Matrix3Xd gradient;
  Eigen::VectorXd variance;
  model.PredictBatch(x, nullptr, &gradient, surface.has_scalar() ? nullptr : &variance);
  if (surface.has_scalar()) variance = surface.vertex_scalar.cast<double>();

  // Seen: near any observed point or touch (brute force over a coarse hash would be faster; the sets are
  // small: ~10³ vertices × ~10³ points).
  Eigen::Matrix3Xf seen(3, observed.size() + static_cast<Eigen::Index>(touches.size()));
  seen.leftCols(observed.size()) = observed.points;
  for (std::size_t i = 0; i < touches.size(); ++i) {
    seen.col(observed.size() + static_cast<Eigen::Index>(i)) = touches[i].point.cast<float>();
  }
  const float seen_d2 = static_cast<float>(o.min_observed_distance_m * o.min_observed_distance_m);
  const double down_limit = -std::sin(o.max_downward_normal_deg * M_PI / 180.0);

  std::vector<Eigen::Index> candidates;
  std::vector<Eigen::Vector3d> normals(static_cast<std::size_t>(V), Eigen::Vector3d::Zero());
  for (Eigen::Index i = 0; i < V; ++i) {
    const double g = gradient.col(i).norm();
    if (!(g > 0.0)) continue;
    const Eigen::Vector3d n = -gradient.col(i) / g;  // ∇f points inward (design §2)
    normals[static_cast<std::size_t>(i)] = n;
    if (n.dot(sensor_origin - x.col(i)) >= 0.0) continue;  // faces the sensor
    if (table_plane) {
      const Eigen::Vector3d up = table_plane->head<3>();
      if (up.dot(x.col(i)) + (*table_plane)[3] < o.min_height_m) continue;
      if (n.dot(up) < down_limit) continue;
    }
    if (seen.cols() > 0 &&
        ((seen.colwise() - surface.vertices.col(i)).colwise().squaredNorm().array() < seen_d2).any()) {
      continue;
    }
    candidates.push_back(i);
  }
  // Highest variance first; ties by index, so the order is deterministic.
  std::stable_sort(candidates.begin(), candidates.end(),
                   [&](Eigen::Index a, Eigen::Index b) { return variance[a] > variance[b]; });
  std::vector<TouchTarget> targets;
  const double sep2 = o.min_separation_m * o.min_separation_m;
  for (Eigen::Index i : candidates) {
    if (static_cast<int>(targets.size()) >= o.max_targets) break;
    const Eigen::Vector3d p = x.col(i);
    bool close = false;
    for (const TouchTarget& t : targets) close = close || (t.point - p).squaredNorm() < sep2;
    for (const Contact& c : touches) close = close || (c.point - p).squaredNorm() < sep2;
    if (close) continue;
    Eigen::Vector3d approach = -normals[static_cast<std::size_t>(i)];
    if (table_plane) {
      // A probe cannot come up from under the table: an approach that rises is levelled (it then starts
      // beside the target at its height, which min_height_m keeps above the table).
      const Eigen::Vector3d up = table_plane->head<3>().normalized();
      const double rise = approach.dot(up);
      if (rise > 0.0) approach = (approach - rise * up).normalized();
    }
    targets.push_back({p, approach, variance[i]});
  }
  return targets;
}

}  // namespace vhgrasp::exploration
