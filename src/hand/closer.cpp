#include "vhgrasp/hand/closer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "vhgrasp/core/convex_hull_2d.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::hand {
namespace {

double ShapeRadius(const Shape& s) {
  switch (s.type) {
    case Shape::Type::kBox:
      return 0.5 * s.size.norm();
    case Shape::Type::kSphere:
      return s.radius_m;
    case Shape::Type::kCapsule:
      return s.radius_m + 0.5 * s.length_m;
    case Shape::Type::kCylinder:
      return std::hypot(s.radius_m, 0.5 * s.length_m);
  }
  return 0.0;
}

double LinkRadius(const Link& link) {
  double r = 0.0;
  for (const Shape& s : link.shapes) r = std::max(r, s.pose.translation().norm() + ShapeRadius(s));
  return r;
}

/// The object's outward normal at a contact (design §5): the face normal where the nearest object point
/// lies inside its face; at an edge or a vertex of the mesh, where the face normal is wrong by up to 90°, the
/// direction from the object point toward the link point (when they are apart).
Eigen::Vector3d ContactNormal(const meshing::CollisionMesh& object, const Eigen::Vector3d& on_object,
                              int face, const Eigen::Vector3d& on_link) {
  const Eigen::Vector3d n = object.FaceNormal(face);
  const TriangleMesh& m = object.mesh();
  const Eigen::Vector3d a = m.vertices.col(m.faces(0, face)).cast<double>();
  const Eigen::Vector3d b = m.vertices.col(m.faces(1, face)).cast<double>();
  const Eigen::Vector3d c = m.vertices.col(m.faces(2, face)).cast<double>();
  // Barycentric coordinates of the point in its face.
  const Eigen::Vector3d v0 = b - a, v1 = c - a, v2 = on_object - a;
  const double d00 = v0.dot(v0), d01 = v0.dot(v1), d11 = v1.dot(v1), d20 = v2.dot(v0), d21 = v2.dot(v1);
  const double den = d00 * d11 - d01 * d01;
  if (!(den > 0.0)) return n;
  const double v = (d11 * d20 - d01 * d21) / den;
  const double w = (d00 * d21 - d01 * d20) / den;
  const double u = 1.0 - v - w;
  constexpr double kEdge = 1e-4;  // relative: within 0.01 % of the face's size of an edge
  if (u > kEdge && v > kEdge && w > kEdge) return n;
  const Eigen::Vector3d toward = on_link - on_object;
  const double length = toward.norm();
  if (length < 1e-7) return n;  // touching exactly: no direction to take
  const Eigen::Vector3d dir = toward / length;
  return dir.dot(n) > 0.0 ? dir : n;
}

}  // namespace

void Closer::Options::Validate() const {
  if (!(max_step_rad > 0.0 && max_step_rad <= 1.0)) {
    throw InvalidArgument("Closer::Options::max_step_rad = " + FormatValue(max_step_rad) +
                          "; must be in (0, 1]");
  }
  if (!(contact_distance_m > 0.0)) {
    throw InvalidArgument("Closer::Options::contact_distance_m = " + FormatValue(contact_distance_m) +
                          "; must be > 0");
  }
  if (!(far_distance_m >= 0.0)) {
    throw InvalidArgument("Closer::Options::far_distance_m = " + FormatValue(far_distance_m) +
                          "; must be >= 0");
  }
  if (!(far_relative_error >= 0.0 && far_relative_error <= 10.0)) {
    throw InvalidArgument("Closer::Options::far_relative_error = " + FormatValue(far_relative_error) +
                          "; must be in [0, 10]");
  }
  if (wrist_lift_m && !(*wrist_lift_m >= 0.0 && *wrist_lift_m <= 0.1)) {
    throw InvalidArgument("Closer::Options::wrist_lift_m = " + FormatValue(*wrist_lift_m) +
                          "; must be in [0, 0.1]");
  }
  if (pad_samples < 2) {
    throw InvalidArgument("Closer::Options::pad_samples = " + std::to_string(pad_samples) + "; must be >= 2");
  }
}

Closer::Closer(const HandModel& hand) : Closer(hand, Options{}) {}

Closer::Closer(const HandModel& hand, Options options) : hand_(hand), options_(std::move(options)) {
  options_.Validate();
  hand_.Preshape(options_.preshape);  // throws for an unknown preshape
  // Reach of link l about the k-th joint of its chain: the joint offsets from that joint's frame down to
  // the link (prismatic travel included) plus the link's bounding radius: no point of the link is farther
  // from the joint's axis, in any pose. Per link, not per joint: a proximal phalanx moves at half the speed
  // of the distal one about the same knuckle, and bounding it by the distal's reach halved its steps.
  link_reach_m_.resize(hand_.links().size());
  for (std::size_t l = 0; l < hand_.links().size(); ++l) {
    const std::vector<int> chain = hand_.JointChain(static_cast<int>(l));
    link_reach_m_[l].assign(chain.size(), 0.0);
    for (std::size_t k = 0; k < chain.size(); ++k) {
      double reach = LinkRadius(hand_.links()[l]);
      for (std::size_t m = k + 1; m < chain.size(); ++m) {
        const Joint& j = hand_.joints()[static_cast<std::size_t>(chain[m])];
        reach += j.origin.translation().norm() +
                 (j.type == Joint::Type::kPrismatic ? std::max(std::abs(j.lower), std::abs(j.upper)) : 0.0);
      }
      link_reach_m_[l][k] = reach;
    }
  }
  // A bounding sphere per link (its shapes' centre and the farthest shape point from it), for the
  // self-collision broad phase.
  link_centre_.assign(hand_.links().size(), Eigen::Vector3d::Zero());
  link_radius_m_.assign(hand_.links().size(), 0.0);
  for (std::size_t l = 0; l < hand_.links().size(); ++l) {
    const auto& shapes = hand_.links()[l].shapes;
    if (shapes.empty()) continue;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const Shape& s : shapes) centre += s.pose.translation();
    centre /= static_cast<double>(shapes.size());
    double radius = 0.0;
    for (const Shape& s : shapes)
      radius = std::max(radius, (s.pose.translation() - centre).norm() + ShapeRadius(s));
    link_centre_[l] = centre;
    link_radius_m_[l] = radius;
  }
  self_pairs_ = SelfCollisionPairs(hand_, hand_.JointValues(hand_.Preshape(options_.preshape)),
                                   options_.contact_distance_m);
}

ClosingResult Closer::Close(const meshing::CollisionMesh& object, const Eigen::Isometry3d& T_object_tcp,
                            const std::optional<Eigen::Vector4d>& obstacle_plane) const {
  const Options& o = options_;
  const HandCollision collision(hand_, object);
  Eigen::Isometry3d T_object_base = T_object_tcp * hand_.tcp().inverse();
  const double max_lift = obstacle_plane ? o.wrist_lift_m.value_or(hand_.wrist_lift_m()) : 0.0;
  double lifted = 0.0;
  ClosingResult result;
  result.T_object_tcp = T_object_tcp;
  result.actuator_values = hand_.Preshape(o.preshape);
  Eigen::VectorXd q = hand_.JointValues(result.actuator_values);
  if (collision.InCollision(T_object_base, q) ||
      (obstacle_plane && collision.BelowPlane(*obstacle_plane, T_object_base, q))) {
    result.starts_in_collision = true;
    result.joint_values = q;
    return result;
  }
  const auto& links = hand_.links();
  const auto& joints = hand_.joints();
  std::vector<std::vector<int>> chains(links.size());
  for (std::size_t l = 0; l < links.size(); ++l) chains[l] = hand_.JointChain(static_cast<int>(l));

  // The last exact distance of each link, kept while the link has not moved since: the final contact pass
  // reuses it instead of querying again (most touching links).
  std::vector<std::optional<LinkDistance>> exact(links.size());
  std::vector<double> last_distance(links.size(), std::numeric_limits<double>::quiet_NaN());
  const HandCollision::StepQuery step_query{o.far_distance_m, o.far_relative_error, o.contact_distance_m};
  // Every actuator closes at once, as Simox closes the actors of an end effector together: each step advances
  // the value of every actuator that still has a joint moving by the same amount (capped at its `closed`). A
  // chain's closing does not depend on another's, except through self-collision and the wrist's lift, which
  // moves them all.
  const auto& actuators = hand_.actuators();
  std::vector<double> ratio(joints.size(), 0.0);
  std::vector<int> actuator_of(joints.size(), -1);
  double max_ratio = 0.0;
  for (std::size_t a = 0; a < actuators.size(); ++a) {
    for (const auto& [j, r] : actuators[a].joints) {
      ratio[static_cast<std::size_t>(j)] = r;
      actuator_of[static_cast<std::size_t>(j)] = static_cast<int>(a);
      max_ratio = std::max(max_ratio, std::abs(r));
    }
  }
  std::vector<double>& values = result.actuator_values;
  std::vector<char> frozen(joints.size(), 0);
  const auto moving = [&](std::size_t j) {
    if (ratio[j] == 0.0 || frozen[j]) return false;
    if (!(values[static_cast<std::size_t>(actuator_of[j])] <
          actuators[static_cast<std::size_t>(actuator_of[j])].closed)) {
      return false;
    }
    const Joint& joint = joints[j];
    const double next = ratio[j] > 0 ? joint.upper : joint.lower;  // the limit it moves toward
    return std::abs(q(static_cast<Eigen::Index>(j)) - next) > 1e-12;
  };
  // Lower bounds on each link's distance to the object: a fresh query, or the last one minus how far the
  // link can have moved since. Only the link that limits the next step is queried, so far-away links cost
  // nothing.
  std::vector<double> bound(links.size(), -1.0);  // < 0: unknown
  std::vector<char> fresh(links.size(), 0);
  std::vector<double> speed(links.size(), 0.0);
  std::vector<char> advancing(actuators.size(), 0);  // the actuators with a joint still moving
  const int max_iterations = 10000 * static_cast<int>(std::max<std::size_t>(1, actuators.size()));
  for (int iteration = 0; iteration < max_iterations && max_ratio > 0.0; ++iteration) {
    // Speed bound of every link per unit of actuator value, from the joints still moving.
    bool any = false;
    std::fill(advancing.begin(), advancing.end(), 0);
    for (std::size_t j = 0; j < joints.size(); ++j) {
      if (moving(j)) advancing[static_cast<std::size_t>(actuator_of[j])] = 1;
    }
    for (std::size_t l = 0; l < links.size(); ++l) {
      speed[l] = 0.0;
      if (links[l].shapes.empty()) continue;
      for (std::size_t k = 0; k < chains[l].size(); ++k) {
        const auto ju = static_cast<std::size_t>(chains[l][k]);
        if (!moving(ju)) continue;
        speed[l] +=
            std::abs(ratio[ju]) * (joints[ju].type == Joint::Type::kRevolute ? link_reach_m_[l][k] : 1.0);
      }
      any = any || speed[l] > 0.0;
    }
    if (!any) break;  // every joint blocked or at its limit
    bool touched = false;
    std::size_t limiting = 0;
    for (;;) {
      // The moving link allowing the smallest step (unknown bounds first).
      double smallest = std::numeric_limits<double>::infinity();
      for (std::size_t l = 0; l < links.size(); ++l) {
        if (speed[l] == 0.0) continue;
        const double allowed = bound[l] < 0.0 ? -1.0 : (bound[l] - 0.5 * o.contact_distance_m) / speed[l];
        if (allowed < smallest) {
          smallest = allowed;
          limiting = l;
        }
      }
      if (fresh[limiting]) break;
      // Far links need only a loose bound, which is far cheaper (FCL skips most of a dense mesh); near ones
      // an exact distance, both for short steps and to decide contact.
      const LinkDistance d = collision.StepDistance(static_cast<int>(limiting), T_object_base, q, step_query,
                                                    last_distance[limiting], &result.distance_queries);
      if (d.exact) exact[limiting] = d;
      bound[limiting] = d.distance_m;
      fresh[limiting] = 1;
      if (d.distance_m <= o.contact_distance_m) {
        // This link touches: it stops the joints up to it; joints distal to it keep closing.
        for (int j : chains[limiting]) frozen[static_cast<std::size_t>(j)] = 1;
        touched = true;
        break;
      }
    }
    if (touched) continue;
    // Conservative advancement, stopping just inside the contact distance.
    double step = std::min((bound[limiting] - 0.5 * o.contact_distance_m) / speed[limiting],
                           o.max_step_rad / max_ratio);
    for (std::size_t a = 0; a < actuators.size(); ++a) {
      if (advancing[a]) step = std::min(step, actuators[a].closed - values[a]);
    }
    // Links of other chains are kept apart the same way: within the contact distance a pair blocks both
    // chains up to its links (no object contact); farther, it bounds the step by its distance over the sum
    // of the two links' speed bounds. A pair whose bounding spheres allow the step already costs no exact
    // distance (most pairs, most steps).
    if (!self_pairs_.empty()) {
      const auto poses = hand_.LinkPoses(q);
      // Where every joint still moving is revolute about one common axis u (the fingers of a hand whose
      // knuckles are parallel), each link moves in its plane normal to u: its extent along u never changes,
      // and two links whose extents along u are apart by more than the contact distance can never meet
      // (two neighbouring fingers), however fast they move.
      std::optional<Eigen::Vector3d> u;
      bool planar = true;
      for (std::size_t ju = 0; ju < joints.size(); ++ju) {
        if (!moving(ju)) continue;
        const Joint& joint = joints[ju];
        const Eigen::Vector3d axis = poses[static_cast<std::size_t>(joint.child)].linear() * joint.axis;
        if (joint.type != Joint::Type::kRevolute || (u && u->cross(axis).norm() > 1e-9)) {
          planar = false;
          break;
        }
        if (!u) u = axis;
      }
      std::vector<std::pair<double, double>> extent;  // per link, [min, max] of u·p over its shapes
      if (planar && u) {
        extent.resize(links.size());
        for (std::size_t l = 0; l < links.size(); ++l) {
          extent[l] = {
              LinkPlaneDistance(links[l], Eigen::Vector4d(u->x(), u->y(), u->z(), 0.0), poses[l]),
              -LinkPlaneDistance(links[l], Eigen::Vector4d(-u->x(), -u->y(), -u->z(), 0.0), poses[l])};
        }
      }
      bool self_blocked = false;
      for (const auto& [pa, pb] : self_pairs_) {
        const auto a_l = static_cast<std::size_t>(pa);
        const auto b_l = static_cast<std::size_t>(pb);
        const double closing_speed = speed[a_l] + speed[b_l];
        if (closing_speed == 0.0) continue;
        if (!extent.empty() && std::max(extent[a_l].first - extent[b_l].second,
                                        extent[b_l].first - extent[a_l].second) > o.contact_distance_m) {
          continue;
        }
        const double apart = (poses[a_l] * link_centre_[a_l] - poses[b_l] * link_centre_[b_l]).norm() -
                             link_radius_m_[a_l] - link_radius_m_[b_l];
        if ((apart - 0.5 * o.contact_distance_m) / closing_speed >= step) continue;
        const double d = LinkLinkDistance(links[a_l], poses[a_l], links[b_l], poses[b_l]);
        if (d <= o.contact_distance_m) {
          for (int j : chains[a_l]) frozen[static_cast<std::size_t>(j)] = 1;
          for (int j : chains[b_l]) frozen[static_cast<std::size_t>(j)] = 1;
          self_blocked = true;
          continue;
        }
        step = std::min(step, (d - 0.5 * o.contact_distance_m) / closing_speed);
      }
      if (self_blocked) continue;
    }
    double dv = std::max(step, 1e-7);
    const auto advanced = [&](double by) {
      Eigen::VectorXd next = q;
      for (std::size_t j = 0; j < joints.size(); ++j) {
        if (ratio[j] == 0.0 || frozen[j]) continue;
        const auto a = static_cast<std::size_t>(actuator_of[j]);
        if (!advancing[a]) continue;
        next(static_cast<Eigen::Index>(j)) = std::clamp(
            ratio[j] * std::min(values[a] + by, actuators[a].closed), joints[j].lower, joints[j].upper);
      }
      return next;
    };
    const auto advance_values = [&](double by) {
      for (std::size_t a = 0; a < actuators.size(); ++a) {
        if (advancing[a]) values[a] = std::min(values[a] + by, actuators[a].closed);
      }
    };
    Eigen::VectorXd next = advanced(dv);
    if (obstacle_plane) {
      // The table is an obstacle too, but not the object: a link may slide along it (a jaw, a fingertip
      // moving parallel to it) and stops only where the motion would take it below; its touch is no
      // contact. The step is cut back by bisection to where every link is still above the plane (the
      // distance is closed form, so this costs no collision queries).
      const auto lowest_link = [&](const Eigen::VectorXd& qq, double& lowest) {
        const auto poses = hand_.LinkPoses(qq);
        std::size_t worst = 0;
        lowest = std::numeric_limits<double>::infinity();
        for (std::size_t l = 0; l < links.size(); ++l) {
          const double h = LinkPlaneDistance(links[l], *obstacle_plane, T_object_base * poses[l]);
          if (h < lowest) {
            lowest = h;
            worst = l;
          }
        }
        return worst;
      };
      // The compliant wrist: where this step takes a link below the plane by `depth`, the hand rises by as
      // much (a shorter step where that is over kMaxLiftStep) when the lift budget allows and no link comes
      // within a quarter of the contact distance of the object (every link moves by the rise: those whose
      // bounds do not clear it are queried where they end). A link touching the object's side slides along
      // it.
      const auto RaiseWrist = [&](double lowest) {
        constexpr double kMaxLiftStep = 0.005;
        const Eigen::Vector3d n = obstacle_plane->head<3>().normalized();
        double by = dv;
        Eigen::VectorXd raised_q = next;
        double rise = -lowest + 0.25 * o.contact_distance_m;
        for (int k = 0; k < 20 && rise > kMaxLiftStep; ++k) {
          by *= 0.5;
          raised_q = advanced(by);
          double low = 0.0;
          lowest_link(raised_q, low);
          rise = std::max(0.0, -low) + 0.25 * o.contact_distance_m;
        }
        if (rise > kMaxLiftStep || lifted + rise > max_lift) return false;
        Eigen::Isometry3d raised = T_object_base;
        raised.translation() += rise * n;
        std::vector<std::optional<LinkDistance>> after(links.size());
        for (std::size_t l = 0; l < links.size(); ++l) {
          if (links[l].shapes.empty()) continue;
          const double moved = speed[l] * by + rise;
          if (bound[l] >= 0.0 && bound[l] - moved >= 0.5 * o.contact_distance_m) continue;
          after[l] = collision.StepDistance(static_cast<int>(l), raised, raised_q, step_query,
                                            last_distance[l], &result.distance_queries);
          if (after[l]->distance_m < 0.25 * o.contact_distance_m) return false;
        }
        T_object_base = raised;
        lifted += rise;
        advance_values(by);
        q = raised_q;
        for (std::size_t l = 0; l < links.size(); ++l) {
          if (after[l]) {
            bound[l] = after[l]->distance_m;
            fresh[l] = 1;
            if (after[l]->exact) {
              exact[l] = after[l];
            } else {
              exact[l].reset();
            }
          } else {
            bound[l] = bound[l] < 0.0 ? -1.0 : std::max(0.0, bound[l] - (speed[l] * by + rise));
            fresh[l] = 0;
            exact[l].reset();
          }
        }
        return true;
      };
      double lowest = 0.0;
      std::size_t worst = lowest_link(next, lowest);
      if (lowest < 0.0 && lifted < max_lift && RaiseWrist(lowest)) continue;
      if (lowest < 0.0) {
        double lo = 0.0, hi = dv;
        for (int k = 0; k < 30 && hi - lo > 1e-7; ++k) {
          const double mid = 0.5 * (lo + hi);
          const std::size_t w = lowest_link(advanced(mid), lowest);
          if (lowest < 0.0) {
            hi = mid;
            worst = w;
          } else {
            lo = mid;
          }
        }
        if (lo <= 1e-6) {
          // Against the table: the joints up to this link stop, distal ones keep closing.
          for (int j : chains[worst]) frozen[static_cast<std::size_t>(j)] = 1;
          continue;
        }
        dv = lo;
        next = advanced(dv);
      }
    }
    advance_values(dv);
    q = next;
    for (std::size_t l = 0; l < links.size(); ++l) {
      if (speed[l] == 0.0) continue;
      bound[l] = bound[l] < 0.0 ? -1.0 : std::max(0.0, bound[l] - speed[l] * dv);
      fresh[l] = 0;
      exact[l].reset();
    }
  }
  result.joint_values = q;
  result.wrist_lift_m = lifted;
  result.T_object_tcp = T_object_base * hand_.tcp();
  result.self_distance_m = SelfDistance(hand_, self_pairs_, hand_.LinkPoses(q));

  // Contacts of every link within the contact distance, over the real overlap. The point queries below look
  // only as far as a sample can be and still count (kSlack keeps one exactly at the limit).
  constexpr double kSlack = 1e-9;
  const auto poses = hand_.LinkPoses(q);
  for (std::size_t l = 0; l < links.size(); ++l) {
    if (links[l].shapes.empty()) continue;
    if (!exact[l]) {
      exact[l] = collision.Distance(static_cast<int>(l), T_object_base, q);
      ++result.distance_queries;
    }
    const LinkDistance& d = *exact[l];
    if (d.distance_m > o.contact_distance_m || d.face < 0) continue;
    const Contact nearest{d.point_on_object,
                          ContactNormal(object, d.point_on_object, d.face, d.point_on_link), links[l].name};
    const Shape& shape = links[l].shapes.front();
    const Eigen::Isometry3d T = T_object_base * poses[l] * shape.pose;
    const int n = o.pad_samples;
    if (shape.type == Shape::Type::kCapsule || shape.type == Shape::Type::kCylinder) {
      // All of the link within the contact distance counts (design §5): sample its axis; where the surface
      // at that sample is as close as the link's nearest point (within the contact distance), it touches.
      // A line contact is reduced to its two ends, a point contact stays one.
      std::vector<Contact> line;
      const int samples = 2 * n + 1;
      for (int i = 0; i < samples; ++i) {
        const double z = (static_cast<double>(i) / (samples - 1) - 0.5) * shape.length_m;
        const Eigen::Vector3d axis_point = T * Eigen::Vector3d(0.0, 0.0, z);
        // Bounded: only a surface near enough to count is looked for (most samples of a link touching at
        // one point have none, and the bound lets the search stop at the hierarchy's top).
        const meshing::SurfaceDistance s = collision.PointDistance(
            axis_point, shape.radius_m + d.distance_m + o.contact_distance_m + kSlack);
        ++result.distance_queries;
        if (s.face < 0 || s.distance_m - shape.radius_m > d.distance_m + o.contact_distance_m) continue;
        line.push_back(
            {s.point_on_mesh, ContactNormal(object, s.point_on_mesh, s.face, axis_point), links[l].name});
      }
      if (line.size() < 2 || (line.front().point - line.back().point).norm() < o.contact_distance_m) {
        result.contacts.push_back(nearest);
      } else {
        result.contacts.push_back(line.front());
        result.contacts.push_back(line.back());
      }
      continue;
    }
    if (shape.type != Shape::Type::kBox) {
      result.contacts.push_back(nearest);
      continue;
    }
    // A box (a pad, the palm): sample each face of the box and keep, on the face with the most, the samples
    // that lie on the overlap: as close to the object as the link itself (within the contact distance) and
    // on an object face opposing it.
    std::vector<Eigen::Vector2d> uv;
    std::vector<Contact> samples;
    for (int axis = 0; axis < 3; ++axis) {
      for (double sign : {1.0, -1.0}) {
        const Eigen::Vector3d pad_normal = T.linear().col(axis) * sign;  // this face's outward normal
        const int u_axis = (axis + 1) % 3;
        const int v_axis = (axis + 2) % 3;
        std::vector<Eigen::Vector2d> face_uv;
        std::vector<Contact> face_samples;
        for (int i = 0; i < n; ++i) {
          for (int k = 0; k < n; ++k) {
            Eigen::Vector3d local = Eigen::Vector3d::Zero();
            local(axis) = sign * 0.5 * shape.size(axis);
            local(u_axis) = (static_cast<double>(i) / (n - 1) - 0.5) * shape.size(u_axis);
            local(v_axis) = (static_cast<double>(k) / (n - 1) - 0.5) * shape.size(v_axis);
            const meshing::SurfaceDistance s =
                collision.PointDistance(T * local, d.distance_m + o.contact_distance_m + kSlack);
            ++result.distance_queries;
            if (s.distance_m <= d.distance_m + o.contact_distance_m && s.face >= 0 &&
                object.FaceNormal(s.face).dot(pad_normal) < -0.8) {
              // A flat face on an edge or a vertex of the mesh pushes along its own normal.
              face_samples.push_back(
                  {s.point_on_mesh,
                   ContactNormal(object, s.point_on_mesh, s.face, s.point_on_mesh - pad_normal),
                   links[l].name});
              face_uv.emplace_back(local(u_axis), local(v_axis));
            }
          }
        }
        if (face_samples.size() > samples.size()) {
          samples = std::move(face_samples);
          uv = std::move(face_uv);
        }
      }
    }
    if (samples.size() < 3) {
      result.contacts.push_back(nearest);
      continue;
    }
    // The corners of the overlap: the samples on the convex hull of their face coordinates.
    const auto hull = ConvexHull2D(uv);
    for (const auto& corner : hull) {
      for (std::size_t i = 0; i < uv.size(); ++i) {
        if (uv[i] == corner) {
          result.contacts.push_back(samples[i]);
          break;
        }
      }
    }
  }
  return result;
}

}  // namespace vhgrasp::hand
