#include "vhgrasp/planning/geometric_filter.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/hand/collision.hpp"

namespace vhgrasp::planning {

std::string FilterResult::Report() const {
  std::ostringstream o;
  o << "S5 kept " << kept.size() << " of " << kept.size() + static_cast<std::size_t>(dropped())
    << " grasps (";
  for (const auto& [planner, n] : kept_by_planner) o << planner << " " << n << ", ";
  o << "dropped " << table_collisions << " hitting the table, " << from_below << " approaching from below, "
    << outside_reach << " outside the reach cone)";
  return o.str();
}

void GeometricFilter::Options::Validate() const {
  if (!(approach_check_m >= 0.0)) {
    throw InvalidArgument("GeometricFilter::Options::approach_check_m = " + FormatValue(approach_check_m) +
                          "; must be >= 0");
  }
  if (!(approach_step_m > 0.0)) {
    throw InvalidArgument("GeometricFilter::Options::approach_step_m = " + FormatValue(approach_step_m) +
                          "; must be > 0");
  }
  if (!std::isfinite(table_clearance_m)) {
    throw InvalidArgument("GeometricFilter::Options::table_clearance_m must be finite");
  }
  if (!(max_approach_elevation_deg >= -90.0 && max_approach_elevation_deg <= 90.0)) {
    throw InvalidArgument("GeometricFilter::Options::max_approach_elevation_deg = " +
                          FormatValue(max_approach_elevation_deg) + "; must be in [-90, 90]");
  }
  if (!(reach_axis_W.allFinite() && reach_axis_W.norm() > 0.0)) {
    throw InvalidArgument("GeometricFilter::Options::reach_axis_W must be a non-zero vector");
  }
  if (!(reach_cone_deg >= 0.0 && reach_cone_deg <= 180.0)) {
    throw InvalidArgument("GeometricFilter::Options::reach_cone_deg = " + FormatValue(reach_cone_deg) +
                          "; must be in [0, 180]");
  }
}

bool GeometricFilter::Options::FromBelow(const Eigen::Vector3d& a) const {
  return a.z() > std::sin(max_approach_elevation_deg * std::numbers::pi / 180.0);
}

bool GeometricFilter::Options::InsideReachCone(const Eigen::Vector3d& a) const {
  return reach_cone_deg >= 180.0 ||
         a.dot(reach_axis_W.normalized()) >= std::cos(reach_cone_deg * std::numbers::pi / 180.0);
}

GeometricFilter::GeometricFilter(const hand::HandModel& hand, Options options)
    : hand_(hand), options_(std::move(options)) {
  options_.Validate();
}

Eigen::VectorXd GraspJointValues(const hand::HandModel& hand, const Grasp& grasp) {
  Eigen::VectorXd q = hand.JointValues(hand.Preshape(grasp.preshape));
  for (const auto& [name, value] : grasp.joints) {
    const int j = hand.JointIndex(name);
    if (j < 0)
      throw InvalidArgument("grasp joint '" + name + "': hand '" + hand.name() + "' has no such joint");
    q(j) = value;
  }
  return q;
}

FilterResult GeometricFilter::Run(const std::vector<Grasp>& grasps) const {
  const Options& o = options_;
  const Eigen::Vector4d table(0.0, 0.0, 1.0, -o.table_clearance_m);
  FilterResult result;
  for (const Grasp& g : grasps) {
    const Eigen::Vector3d a = g.approach_W();
    if (o.FromBelow(a)) {
      ++result.from_below;
      continue;
    }
    if (!o.InsideReachCone(a)) {
      ++result.outside_reach;
      continue;
    }
    const Eigen::Isometry3d base = g.pose_W * hand_.tcp().inverse();
    bool hits = hand::HandBelowPlane(hand_, table, base, GraspJointValues(hand_, g));
    const Eigen::VectorXd open = hand_.JointValues(hand_.Preshape(g.preshape));
    for (double back = 0.0; !hits && back <= o.approach_check_m + 1e-12; back += o.approach_step_m) {
      Eigen::Isometry3d moved = base;
      moved.translation() -= back * a;
      hits = hand::HandBelowPlane(hand_, table, moved, open);
    }
    if (hits) {
      ++result.table_collisions;
      continue;
    }
    ++result.kept_by_planner[g.planner];
    result.kept.push_back(g);
  }
  return result;
}

}  // namespace vhgrasp::planning
