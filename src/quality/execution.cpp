#include "vhgrasp/quality/execution.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"

namespace vhgrasp::quality {

std::string_view ToString(StopReason reason) {
  switch (reason) {
    case StopReason::kObject:
      return "object";
    case StopReason::kTable:
      return "table";
    case StopReason::kOvershoot:
      return "overshoot";
    case StopReason::kStartBlocked:
      return "start_blocked";
  }
  return "unknown";
}

std::optional<double> ApproachUntilContact(const hand::HandModel& hand, const hand::HandCollision& collision,
                                           const Eigen::VectorXd& q, const Eigen::Isometry3d& T_object_tcp,
                                           double max_travel_m, double tolerance_m,
                                           const hand::HandCollision::StepQuery& query) {
  const Eigen::Vector3d approach = T_object_tcp.linear().col(2);
  const Eigen::Isometry3d tcp_base = hand.tcp().inverse();
  const auto base_at = [&](double travel) {
    Eigen::Isometry3d T = T_object_tcp;
    T.translation() += travel * approach;
    return T * tcp_base;
  };
  const std::size_t links = hand.links().size();
  // Distance of the whole open hand to the mesh (< 0: intersecting).
  const auto distance = [&](double travel) {
    double d = std::numeric_limits<double>::infinity();
    const Eigen::Isometry3d base = base_at(travel);
    for (std::size_t l = 0; l < links; ++l) {
      const hand::LinkDistance ld = collision.Distance(static_cast<int>(l), base, q);
      d = std::min(d, ld.colliding ? -1.0 : ld.distance_m);
    }
    return d;
  };
  // Lower bounds on every link's distance at the current position: a translation by s lowers each by at most
  // s, so only the link with the smallest bound is queried again (far links cost nothing).
  std::vector<double> bound(links, -1.0);  // < 0: unknown
  std::vector<char> fresh(links, 0);
  std::vector<double> last_distance(links, std::numeric_limits<double>::quiet_NaN());
  double travel = 0.0;
  double free_travel = 0.0;
  for (int iteration = 0; iteration < 1000; ++iteration) {
    double d = 0.0;
    for (;;) {
      std::size_t limiting = 0;
      for (std::size_t l = 1; l < links; ++l) {
        if (bound[l] < bound[limiting]) limiting = l;
      }
      if (fresh[limiting]) {
        d = bound[limiting];
        break;
      }
      // As in the closer: a far link needs only a loose lower bound (cheap), a near one an exact distance.
      const hand::LinkDistance ld = collision.StepDistance(static_cast<int>(limiting), base_at(travel), q,
                                                           query, last_distance[limiting]);
      fresh[limiting] = 1;
      if (ld.colliding) {
        d = -1.0;
        break;
      }
      bound[limiting] = ld.distance_m;
    }
    if (d < 0.0) {
      // Stepped into the mesh (distances are exact only up to FCL's accuracy): bisect between the last free
      // position and here.
      double inside = travel;
      while (inside - free_travel > tolerance_m) {
        const double mid = 0.5 * (free_travel + inside);
        (distance(mid) < 0.0 ? inside : free_travel) = mid;
      }
      return free_travel;
    }
    free_travel = travel;
    if (d <= tolerance_m) return travel;
    if (travel >= max_travel_m) return std::nullopt;
    // A translation by d moves every hand point by d: it cannot pass through the mesh.
    const double next = std::min(max_travel_m, travel + std::max(d - 0.5 * tolerance_m, 0.5 * tolerance_m));
    const double step = next - travel;
    travel = next;
    for (std::size_t l = 0; l < links; ++l) {
      if (bound[l] >= 0.0) bound[l] = std::max(0.0, bound[l] - step);
      fresh[l] = 0;
    }
  }
  return std::nullopt;
}

void GraspExecutor::Options::Validate() const {
  const auto check = [](const char* name, double v, double lo, double hi) {
    if (!(v >= lo && v <= hi)) {
      throw InvalidArgument(std::string("GraspExecutor::Options::") + name + " = " + FormatValue(v) +
                            "; must be in [" + FormatValue(lo) + ", " + FormatValue(hi) + "]");
    }
  };
  check("approach_start_m", approach_start_m, 0.0, 1.0);
  check("max_start_m", max_start_m, approach_start_m, 2.0);
  check("start_step_m", start_step_m, 1e-4, 0.1);
  check("approach_overshoot_m", approach_overshoot_m, 0.0, 0.5);
  check("contact_tolerance_m", contact_tolerance_m, 1e-6, 0.01);
  check("retreat_m", retreat_m, 0.0, 0.1);
  closer.Validate();
}

GraspExecutor::GraspExecutor(const hand::HandModel& hand, const meshing::CollisionMesh& object,
                             Options options)
    : hand_(hand), object_(object), options_(std::move(options)) {
  options_.Validate();
  for (const auto& [name, values] : hand.preshapes()) {
    hand::Closer::Options c = options_.closer;
    c.preshape = name;
    closers_.emplace(name, hand::Closer(hand, c));
  }
  inside_test_ = meshing::IsWatertight(object.mesh());
  if (object.mesh().num_vertices() > 0) {
    box_lo_ = object.mesh().vertices.rowwise().minCoeff().cast<double>();
    box_hi_ = object.mesh().vertices.rowwise().maxCoeff().cast<double>();
  }
}

bool GraspExecutor::Blocked(const Eigen::Isometry3d& T_object_tcp, const Eigen::VectorXd& q,
                            const std::optional<Eigen::Vector4d>& table) const {
  const Eigen::Isometry3d base = T_object_tcp * hand_.tcp().inverse();
  if (table && hand::HandBelowPlane(hand_, *table, base, q)) return true;
  const hand::HandCollision collision(hand_, object_);
  if (collision.InCollision(base, q)) return true;
  if (!inside_test_) return false;
  // A hand that crosses no surface is either wholly outside or wholly inside (its links are connected): one
  // point of it decides. The base link's first shape's centre lies inside the palm, never on its face.
  Eigen::Vector3d probe = base.translation();
  const auto& base_link = hand_.links().front();
  if (!base_link.shapes.empty()) probe = base * base_link.shapes.front().pose.translation();
  if ((probe.array() < box_lo_.array()).any() || (probe.array() > box_hi_.array()).any()) return false;
  return meshing::WindingNumber(object_.mesh(), probe) > 0.5;
}

std::optional<double> TravelUntilPlane(const hand::HandModel& hand, const Eigen::Vector4d& table,
                                       const Eigen::Isometry3d& T_object_tcp, const Eigen::VectorXd& q,
                                       double max_travel_m, double tolerance_m) {
  const Eigen::Vector3d approach = T_object_tcp.linear().col(2);
  const auto below = [&](double t) {
    Eigen::Isometry3d T = T_object_tcp;
    T.translation() += t * approach;
    return hand::HandBelowPlane(hand, table, T * hand.tcp().inverse(), q);
  };
  if (below(0.0)) return std::nullopt;
  if (!below(max_travel_m)) return max_travel_m;
  double lo = 0.0, hi = max_travel_m;
  while (hi - lo > tolerance_m) {
    const double mid = 0.5 * (lo + hi);
    (below(mid) ? hi : lo) = mid;
  }
  return lo;
}

Execution GraspExecutor::Execute(const Eigen::Isometry3d& G, const std::string& preshape,
                                 const std::optional<Eigen::Vector4d>& table) const {
  const auto closer = closers_.find(preshape);
  if (closer == closers_.end()) {
    throw InvalidArgument("GraspExecutor: hand '" + hand_.name() + "' has no preshape '" + preshape + "'");
  }
  const Options& o = options_;
  const Eigen::VectorXd q = hand_.JointValues(hand_.Preshape(preshape));
  const Eigen::Vector3d approach = G.linear().col(2);
  const auto behind = [&](double back) {
    Eigen::Isometry3d T = G;
    T.translation() -= back * approach;
    return T;
  };
  Execution e;
  e.T_object_tcp = G;
  double back = o.approach_start_m;
  while (Blocked(behind(back), q, table)) {
    back += o.start_step_m;
    if (back > o.max_start_m + 1e-12) {
      e.stop = StopReason::kStartBlocked;
      e.start_back_m = o.max_start_m;
      e.closing.starts_in_collision = true;
      e.closing.T_object_tcp = e.T_object_tcp;
      return e;
    }
  }
  e.start_back_m = back;
  const double max_travel = back + o.approach_overshoot_m;
  const hand::HandCollision collision(hand_, object_);
  const hand::HandCollision::StepQuery query{o.closer.far_distance_m, o.closer.far_relative_error,
                                             o.contact_tolerance_m};
  double travel = max_travel;
  e.stop = StopReason::kOvershoot;
  if (const auto touch =
          ApproachUntilContact(hand_, collision, q, behind(back), max_travel, o.contact_tolerance_m, query)) {
    travel = *touch;
    e.stop = StopReason::kObject;
  }
  if (table) {
    // The table stops the move where the open hand first reaches it.
    const std::optional<double> to_table =
        TravelUntilPlane(hand_, *table, behind(back), q, travel, o.contact_tolerance_m);
    if (to_table && *to_table < travel) {
      travel = *to_table;
      e.stop = StopReason::kTable;
    }
  }
  e.approach_distance_m = travel;
  const double retreat = e.stop == StopReason::kOvershoot ? 0.0 : std::min(o.retreat_m, travel);
  e.T_object_tcp = behind(back - travel + retreat);
  e.closing = closer->second.Close(object_, e.T_object_tcp, table);
  return e;
}

}  // namespace vhgrasp::quality
