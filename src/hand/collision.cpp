#include "vhgrasp/hand/collision.hpp"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/detail/gjk_solver_indep.h>
#include <fcl/narrowphase/detail/traversal/collision_node.h>
#include <fcl/narrowphase/detail/traversal/distance/mesh_shape_distance_traversal_node.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "meshing/fcl_mesh.hpp"
#include "vhgrasp/core/closest_points.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::hand {

namespace {

/// Calls f with the shape as its FCL type (fcl::Boxd, Sphered, Capsuled or Cylinderd): the one place that
/// maps our shapes onto FCL's.
template <class F>
decltype(auto) WithFclShape(const Shape& s, F&& f) {
  switch (s.type) {
    case Shape::Type::kBox:
      return f(fcl::Boxd(s.size.x(), s.size.y(), s.size.z()));
    case Shape::Type::kSphere:
      return f(fcl::Sphered(s.radius_m));
    case Shape::Type::kCapsule:
      return f(fcl::Capsuled(s.radius_m, s.length_m));
    case Shape::Type::kCylinder:
      return f(fcl::Cylinderd(s.radius_m, s.length_m));
  }
  throw InvalidArgument("HandCollision: unknown shape type");
}

std::shared_ptr<fcl::CollisionGeometryd> MakeGeometry(const Shape& s) {
  return WithFclShape(s, [](const auto& shape) -> std::shared_ptr<fcl::CollisionGeometryd> {
    return std::make_shared<std::decay_t<decltype(shape)>>(shape);
  });
}

fcl::DistanceResultd ShapeDistance(const meshing::CollisionMesh::Impl& mesh, const Shape& s,
                                   const fcl::Transform3d& T, double relative_error) {
  return WithFclShape(s, [&](const auto& shape) {
    return meshing::detail::MeshShapeDistance(mesh, shape, T, relative_error);
  });
}

/// The link's shapes as FCL objects placed in the object frame.
std::vector<fcl::CollisionObjectd> LinkObjects(const HandModel& hand, int link,
                                               const Eigen::Isometry3d& T_object_base,
                                               const Eigen::VectorXd& q) {
  const auto poses = hand.LinkPoses(q);
  std::vector<fcl::CollisionObjectd> objects;
  for (const Shape& s : hand.links()[static_cast<std::size_t>(link)].shapes) {
    const Eigen::Isometry3d T = T_object_base * poses[static_cast<std::size_t>(link)] * s.pose;
    objects.emplace_back(MakeGeometry(s), fcl::Transform3d(T.matrix()));
  }
  return objects;
}

}  // namespace

HandCollision::HandCollision(const HandModel& hand, const meshing::CollisionMesh& object)
    : hand_(hand), object_(object) {}

bool HandCollision::LinkInCollision(int link, const Eigen::Isometry3d& T_object_base,
                                    const Eigen::VectorXd& joint_values) const {
  const fcl::CollisionObjectd& target = *object_.impl().object;
  for (const auto& o : LinkObjects(hand_, link, T_object_base, joint_values)) {
    fcl::CollisionRequestd request;
    request.gjk_solver_type = fcl::GST_INDEP;
    fcl::CollisionResultd result;
    if (fcl::collide(&o, &target, request, result) > 0) return true;
  }
  return false;
}

bool HandCollision::InCollision(const Eigen::Isometry3d& T_object_base,
                                const Eigen::VectorXd& joint_values) const {
  for (std::size_t l = 0; l < hand_.links().size(); ++l) {
    if (LinkInCollision(static_cast<int>(l), T_object_base, joint_values)) return true;
  }
  return false;
}

LinkDistance HandCollision::Distance(int link, const Eigen::Isometry3d& T_object_base,
                                     const Eigen::VectorXd& joint_values, double relative_error) const {
  if (!(relative_error >= 0.0)) {
    throw InvalidArgument("HandCollision::Distance: relative_error = " + FormatValue(relative_error) +
                          "; must be >= 0");
  }
  LinkDistance best;
  best.distance_m = std::numeric_limits<double>::infinity();
  const Link& l = hand_.links().at(static_cast<std::size_t>(link));
  if (l.shapes.empty()) return best;
  const Eigen::Isometry3d T_link =
      T_object_base * hand_.LinkPoses(joint_values)[static_cast<std::size_t>(link)];
  for (const Shape& s : l.shapes) {
    // No separate collision query: the traversal's distance is ≤ 0 exactly when a shape meets a triangle
    // (a negative leaf distance, or GJK's −1 for a penetrating box), and the distance is needed anyway.
    const fcl::DistanceResultd r =
        ShapeDistance(object_.impl(), s, fcl::Transform3d((T_link * s.pose).matrix()), relative_error);
    const bool colliding = r.min_distance <= 0.0;
    const double bound = colliding ? 0.0 : r.min_distance / (1.0 + relative_error);
    if (best.colliding || (!colliding && bound >= best.distance_m)) continue;
    best.colliding = colliding;
    best.distance_m = bound;
    best.point_on_object = r.nearest_points[0];
    best.point_on_link = r.nearest_points[1];
    best.face = r.b1;
  }
  best.exact = relative_error == 0.0 || best.colliding;  // pruning never hides a triangle the link meets
  return best;
}

LinkDistance HandCollision::StepDistance(int link, const Eigen::Isometry3d& T_object_base,
                                         const Eigen::VectorXd& joint_values, const StepQuery& query,
                                         double& last_distance_m, int* queries) const {
  const bool far = !(last_distance_m <= query.far_distance_m);  // never queried counts as far
  LinkDistance d = Distance(link, T_object_base, joint_values, far ? query.far_relative_error : 0.0);
  int made = 1;
  if (!d.exact && d.distance_m <= query.exact_within_m) {
    d = Distance(link, T_object_base, joint_values);
    ++made;
  }
  last_distance_m = d.distance_m;
  if (queries != nullptr) *queries += made;
  return d;
}

meshing::SurfaceDistance HandCollision::PointDistance(const Eigen::Vector3d& point,
                                                      double max_distance_m) const {
  return object_.PointDistance(point, max_distance_m);
}

bool HandCollision::BelowPlane(const Eigen::Vector4d& plane, const Eigen::Isometry3d& T_object_base,
                               const Eigen::VectorXd& joint_values) const {
  return HandBelowPlane(hand_, plane, T_object_base, joint_values);
}

double LinkPlaneDistance(const Link& link, const Eigen::Vector4d& plane,
                         const Eigen::Isometry3d& T_frame_link) {
  const Eigen::Vector3d n = plane.head<3>();
  double lowest = std::numeric_limits<double>::infinity();
  for (const Shape& s : link.shapes) {
    const Eigen::Isometry3d T = T_frame_link * s.pose;
    const Eigen::Vector3d c = T.translation();
    const Eigen::Vector3d n_shape = T.linear().transpose() * n;  // the normal in the shape's axes
    const double centre = n.dot(c) + plane[3];
    double d = centre;
    switch (s.type) {
      case Shape::Type::kBox:
        d -= 0.5 * (n_shape.cwiseAbs().dot(s.size));
        break;
      case Shape::Type::kSphere:
        d -= s.radius_m;
        break;
      case Shape::Type::kCapsule:  // axis z, caps centred at ±length/2
        d -= 0.5 * s.length_m * std::abs(n_shape.z()) + s.radius_m;
        break;
      case Shape::Type::kCylinder:  // axis z, flat ends at ±length/2
        d -= 0.5 * s.length_m * std::abs(n_shape.z()) +
             s.radius_m * std::sqrt(std::max(0.0, 1.0 - n_shape.z() * n_shape.z()));
        break;
    }
    lowest = std::min(lowest, d);
  }
  return lowest;
}

namespace {

/// A sphere or a capsule as its axis segment (a sphere's is a point) and radius, in the frame of T.
bool RoundAxis(const Shape& s, const Eigen::Isometry3d& T, Eigen::Vector3d& p0, Eigen::Vector3d& p1) {
  if (s.type != Shape::Type::kSphere && s.type != Shape::Type::kCapsule) return false;
  const double half = s.type == Shape::Type::kCapsule ? 0.5 * s.length_m : 0.0;
  p0 = T * Eigen::Vector3d(0.0, 0.0, -half);
  p1 = T * Eigen::Vector3d(0.0, 0.0, half);
  return true;
}

double ShapeShapeDistance(const Shape& a, const Eigen::Isometry3d& T_a, const Shape& b,
                          const Eigen::Isometry3d& T_b) {
  Eigen::Vector3d a0, a1, b0, b1;
  if (RoundAxis(a, T_a, a0, a1) && RoundAxis(b, T_b, b0, b1)) {
    return ClosestPointsSegmentSegment(a0, a1, b0, b1).distance - a.radius_m - b.radius_m;
  }
  const fcl::CollisionObjectd oa(MakeGeometry(a), fcl::Transform3d(T_a.matrix()));
  const fcl::CollisionObjectd ob(MakeGeometry(b), fcl::Transform3d(T_b.matrix()));
  fcl::DistanceRequestd request;
  request.enable_nearest_points = false;
  request.gjk_solver_type = fcl::GST_INDEP;
  fcl::DistanceResultd result;
  const double d = fcl::distance(&oa, &ob, request, result);
  if (d > 0.0) return d;
  // They meet: GJK says only that; the depth comes from the collision query's contacts (EPA).
  fcl::CollisionRequestd contact_request(1, true);
  fcl::CollisionResultd contacts;
  fcl::collide(&oa, &ob, contact_request, contacts);
  double depth = 0.0;
  for (std::size_t i = 0; i < contacts.numContacts(); ++i) {
    depth = std::max(depth, contacts.getContact(i).penetration_depth);
  }
  return -depth;
}

}  // namespace

double LinkLinkDistance(const Link& a, const Eigen::Isometry3d& T_frame_a, const Link& b,
                        const Eigen::Isometry3d& T_frame_b) {
  double nearest = std::numeric_limits<double>::infinity();
  for (const Shape& sa : a.shapes) {
    for (const Shape& sb : b.shapes) {
      nearest = std::min(nearest, ShapeShapeDistance(sa, T_frame_a * sa.pose, sb, T_frame_b * sb.pose));
    }
  }
  return nearest;
}

std::vector<std::pair<int, int>> SelfCollisionPairs(const HandModel& hand,
                                                    const Eigen::VectorXd& joint_values,
                                                    double min_distance_m) {
  const auto& links = hand.links();
  const auto poses = hand.LinkPoses(joint_values);
  std::vector<std::vector<int>> chains(links.size());
  for (std::size_t l = 0; l < links.size(); ++l) chains[l] = hand.JointChain(static_cast<int>(l));
  std::vector<std::pair<int, int>> pairs;
  for (std::size_t a = 0; a < links.size(); ++a) {
    for (std::size_t b = a + 1; b < links.size(); ++b) {
      if (links[a].shapes.empty() || links[b].shapes.empty()) continue;
      const bool shared = std::any_of(chains[a].begin(), chains[a].end(), [&](int j) {
        return std::find(chains[b].begin(), chains[b].end(), j) != chains[b].end();
      });
      // Adjacent links (a joint's parent and child: the palm and a proximal phalanx) meet at the joint by
      // design and are not checked, as in an SRDF's "Adjacent" rule.
      const bool adjacent = std::any_of(hand.joints().begin(), hand.joints().end(), [&](const Joint& j) {
        return (j.parent == static_cast<int>(a) && j.child == static_cast<int>(b)) ||
               (j.parent == static_cast<int>(b) && j.child == static_cast<int>(a));
      });
      if (shared || adjacent) continue;
      if (LinkLinkDistance(links[a], poses[a], links[b], poses[b]) > min_distance_m) {
        pairs.emplace_back(static_cast<int>(a), static_cast<int>(b));
      }
    }
  }
  return pairs;
}

double SelfDistance(const HandModel& hand, const std::vector<std::pair<int, int>>& pairs,
                    const std::vector<Eigen::Isometry3d>& link_poses) {
  double nearest = std::numeric_limits<double>::infinity();
  for (const auto& [a, b] : pairs) {
    nearest = std::min(
        nearest,
        LinkLinkDistance(hand.links()[static_cast<std::size_t>(a)], link_poses[static_cast<std::size_t>(a)],
                         hand.links()[static_cast<std::size_t>(b)], link_poses[static_cast<std::size_t>(b)]));
  }
  return nearest;
}

bool HandBelowPlane(const HandModel& hand, const Eigen::Vector4d& plane,
                    const Eigen::Isometry3d& T_frame_base, const Eigen::VectorXd& joint_values) {
  const auto poses = hand.LinkPoses(joint_values);
  for (std::size_t l = 0; l < hand.links().size(); ++l) {
    if (LinkPlaneDistance(hand.links()[l], plane, T_frame_base * poses[l]) < 0.0) return true;
  }
  return false;
}

}  // namespace vhgrasp::hand
