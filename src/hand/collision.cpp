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

bool HandBelowPlane(const HandModel& hand, const Eigen::Vector4d& plane,
                    const Eigen::Isometry3d& T_frame_base, const Eigen::VectorXd& joint_values) {
  const auto poses = hand.LinkPoses(joint_values);
  for (std::size_t l = 0; l < hand.links().size(); ++l) {
    if (LinkPlaneDistance(hand.links()[l], plane, T_frame_base * poses[l]) < 0.0) return true;
  }
  return false;
}

}  // namespace vhgrasp::hand
