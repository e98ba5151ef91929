#include "vhgrasp/sim/touch_simulator.hpp"

#include <cmath>
#include <limits>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"

namespace vhgrasp::sim {

std::string_view ToString(TouchResult result) {
  switch (result) {
    case TouchResult::kTouched:
      return "touched";
    case TouchResult::kMissed:
      return "missed";
    case TouchResult::kBlockedByTable:
      return "blocked_by_table";
    case TouchResult::kStartsInside:
      return "starts_inside";
  }
  return "?";
}

void TouchSimulator::Options::Validate() const {
  const auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw InvalidArgument(std::string("TouchSimulator::Options::") + name + " = " + FormatValue(v) +
                            "; must be > 0");
    }
  };
  positive(fingertip_radius_m, "fingertip_radius_m");
  positive(start_distance_m, "start_distance_m");
  positive(max_travel_m, "max_travel_m");
  positive(contact_tolerance_m, "contact_tolerance_m");
  if (max_steps < 1) throw InvalidArgument("TouchSimulator::Options::max_steps must be >= 1");
  if (table_plane && !(table_plane->head<3>().norm() > 0.0)) {
    throw InvalidArgument("TouchSimulator::Options::table_plane: the normal must be non-zero");
  }
}

TouchSimulator::TouchSimulator(const TriangleMesh& truth, Options options) : options_(options), mesh_(truth) {
  options_.Validate();
  if (options_.table_plane) {
    const double n = options_.table_plane->head<3>().norm();
    *options_.table_plane /= n;
  }
}

TouchOutcome TouchSimulator::Touch(const exploration::TouchTarget& target) const {
  const Options& o = options_;
  TouchOutcome out;
  const double norm = target.approach.norm();
  if (!(norm > 0.0) || !target.point.allFinite()) {
    throw InvalidArgument("TouchSimulator::Touch: the target needs a finite point and a non-zero approach");
  }
  const Eigen::Vector3d a = target.approach / norm;
  const Eigen::Vector3d start = target.point - o.start_distance_m * a;
  const double r = o.fingertip_radius_m;
  // Travel until the fingertip would reach the table.
  double table_limit = std::numeric_limits<double>::infinity();
  if (o.table_plane) {
    const Eigen::Vector3d n = o.table_plane->head<3>();
    const double height = n.dot(start) + (*o.table_plane)[3] - r;
    if (height < 0.0) {
      out.result = TouchResult::kBlockedByTable;
      out.fingertip_centre = start;
      return out;
    }
    if (a.dot(n) < 0.0) table_limit = height / -a.dot(n);
  }
  const meshing::SurfaceDistance d0 = mesh_.PointDistance(start);
  out.steps = 1;
  if (d0.distance_m - r <= o.contact_tolerance_m || meshing::WindingNumber(mesh_.mesh(), start) > 0.5) {
    out.result = TouchResult::kStartsInside;
    out.fingertip_centre = start;
    return out;
  }
  double t = 0.0;
  double gap = d0.distance_m - r;
  meshing::SurfaceDistance d = d0;
  const double limit = std::min(o.max_travel_m, table_limit);
  while (true) {
    if (gap <= o.contact_tolerance_m) {
      out.result = TouchResult::kTouched;
      out.contact.point = d.point_on_mesh;
      out.contact.normal = mesh_.FaceNormal(d.face);
      out.contact.link = "fingertip";
      break;
    }
    if (t + gap > limit || out.steps >= o.max_steps) {
      t = std::min(t + gap, limit);
      out.result = (table_limit <= o.max_travel_m && t >= table_limit) ? TouchResult::kBlockedByTable
                                                                       : TouchResult::kMissed;
      break;
    }
    t += gap;
    d = mesh_.PointDistance(start + t * a);
    ++out.steps;
    gap = d.distance_m - r;
  }
  out.travel_m = t;
  out.fingertip_centre = start + t * a;
  return out;
}

exploration::TouchFunction TouchSimulator::AsFunction() const {
  return [this](const exploration::TouchTarget& target) -> std::optional<Contact> {
    const TouchOutcome o = Touch(target);
    if (o.result != TouchResult::kTouched) return std::nullopt;
    return o.contact;
  };
}

}  // namespace vhgrasp::sim
