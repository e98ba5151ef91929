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

#include "vhgrasp/core/closest_points.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::hand {

struct CollisionMesh::Impl {
  TriangleMesh mesh;
  Eigen::Matrix3Xd normals;
  std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> bvh;
  /// The mesh as a collision object at the identity, made once: constructing one walks every vertex to
  /// compute its bounding box, which cost more than the queries themselves when done per query.
  std::shared_ptr<const fcl::CollisionObjectd> object;
};

CollisionMesh::CollisionMesh(const TriangleMesh& mesh) {
  mesh.Validate();
  if (mesh.num_faces() == 0) throw InvalidArgument("CollisionMesh: the mesh has no faces");
  auto impl = std::make_shared<Impl>();
  impl->mesh = mesh;
  std::vector<fcl::Vector3d> vertices(static_cast<std::size_t>(mesh.num_vertices()));
  for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v)
    vertices[static_cast<std::size_t>(v)] = mesh.vertices.col(v).cast<double>();
  std::vector<fcl::Triangle> triangles(static_cast<std::size_t>(mesh.num_faces()));
  impl->normals.resize(3, mesh.num_faces());
  Eigen::Matrix3Xd vertex_normals = Eigen::Matrix3Xd::Zero(3, mesh.num_vertices());  // area-weighted sums
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const auto a = static_cast<std::size_t>(mesh.faces(0, f));
    const auto b = static_cast<std::size_t>(mesh.faces(1, f));
    const auto c = static_cast<std::size_t>(mesh.faces(2, f));
    triangles[static_cast<std::size_t>(f)] = fcl::Triangle(a, b, c);
    const Eigen::Vector3d n = (vertices[b] - vertices[a]).cross(vertices[c] - vertices[a]);
    impl->normals.col(f) = n;
    for (int k = 0; k < 3; ++k) vertex_normals.col(mesh.faces(k, f)) += n;
  }
  // A zero-area face (decimation and marching cubes make a few) has no normal of its own: it takes the mean
  // of its corners' normals, so every contact on the mesh has an outward normal.
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    Eigen::Vector3d n = impl->normals.col(f);
    const double area2 = n.norm();
    const double scale = (vertices[static_cast<std::size_t>(mesh.faces(1, f))] -
                          vertices[static_cast<std::size_t>(mesh.faces(0, f))])
                             .squaredNorm();
    if (!(area2 > 1e-12 * scale) || !(area2 > 0.0)) {
      n = vertex_normals.col(mesh.faces(0, f)) + vertex_normals.col(mesh.faces(1, f)) +
          vertex_normals.col(mesh.faces(2, f));
    }
    impl->normals.col(f) = n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::Zero();
  }
  impl->bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  impl->bvh->beginModel(static_cast<int>(triangles.size()), static_cast<int>(vertices.size()));
  impl->bvh->addSubModel(vertices, triangles);
  impl->bvh->endModel();
  impl->object = std::make_shared<const fcl::CollisionObjectd>(impl->bvh, fcl::Transform3d::Identity());
  impl_ = impl;
}

CollisionMesh::~CollisionMesh() = default;
CollisionMesh::CollisionMesh(const CollisionMesh&) = default;
CollisionMesh& CollisionMesh::operator=(const CollisionMesh&) = default;
const TriangleMesh& CollisionMesh::mesh() const { return impl_->mesh; }
Eigen::Vector3d CollisionMesh::FaceNormal(int face) const { return impl_->normals.col(face); }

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

/// FCL's own GJK solver with one leaf test replaced: a capsule against a triangle is the distance between
/// the capsule's segment and the triangle, in closed form (core/closest_points), less the radius. GJK took
/// 2–3 µs per triangle for it here, and a finger near a dense mesh visits hundreds of triangles per query.
struct LeafSolver : fcl::detail::GJKSolver_indep<double> {
  template <typename Shape>
  bool shapeTriangleDistance(const Shape& shape, const fcl::Transform3d& T_shape, const fcl::Vector3d& p1,
                             const fcl::Vector3d& p2, const fcl::Vector3d& p3, const fcl::Transform3d& T_mesh,
                             double* distance, fcl::Vector3d* on_shape, fcl::Vector3d* on_triangle) const {
    if constexpr (std::is_same_v<Shape, fcl::Capsuled>) {
      const Eigen::Vector3d half = T_shape.linear().col(2) * (0.5 * shape.lz);
      const ClosestPoints c = ClosestPointsSegmentTriangle(
          T_shape.translation() - half, T_shape.translation() + half, T_mesh * p1, T_mesh * p2, T_mesh * p3);
      *distance = c.distance - shape.radius;
      const Eigen::Vector3d toward = c.distance > 0.0
                                         ? Eigen::Vector3d((c.on_second - c.on_first) / c.distance)
                                         : Eigen::Vector3d::Zero();
      if (on_shape) *on_shape = c.on_first + shape.radius * toward;
      if (on_triangle) *on_triangle = c.on_second;
      return *distance > 0.0;
    } else {
      return GJKSolver_indep::shapeTriangleDistance(shape, T_shape, p1, p2, p3, T_mesh, distance, on_shape,
                                                    on_triangle);
    }
  }
  /// The same with the triangle given in the frame the shape is placed in (FCL's unoriented nodes).
  template <typename Shape>
  bool shapeTriangleDistance(const Shape& shape, const fcl::Transform3d& T_shape, const fcl::Vector3d& p1,
                             const fcl::Vector3d& p2, const fcl::Vector3d& p3, double* distance,
                             fcl::Vector3d* on_shape, fcl::Vector3d* on_triangle) const {
    return shapeTriangleDistance(shape, T_shape, p1, p2, p3, fcl::Transform3d::Identity(), distance, on_shape,
                                 on_triangle);
  }
};

/// Distance between the mesh (at the identity) and one shape, by FCL's OBBRSS traversal with LeafSolver.
/// relative_error = e > 0 lets the search skip every subtree whose bounding volume is at least
/// min_distance / (1 + e) away, so the reported d satisfies d / (1 + e) ≤ true ≤ d. (FCL's request carries
/// rel_err and abs_err but its mesh–shape initialize() leaves them at 0 in the node, and the node prunes only
/// when both tolerances allow it, so they are set on the node here, abs_err at infinity.)
template <typename Shape>
fcl::DistanceResultd MeshShapeDistance(const CollisionMesh::Impl& mesh, const Shape& shape,
                                       const fcl::Transform3d& T_shape, double relative_error) {
  const LeafSolver solver;
  const fcl::DistanceRequestd request(/*enable_nearest_points=*/true);
  fcl::DistanceResultd result;
  fcl::detail::MeshShapeDistanceTraversalNodeOBBRSS<Shape, LeafSolver> node;
  fcl::detail::initialize(node, *mesh.bvh, fcl::Transform3d::Identity(), shape, T_shape, &solver, request,
                          result);
  if (relative_error > 0.0) {
    node.rel_err = relative_error;
    node.abs_err = std::numeric_limits<double>::infinity();
  }
  fcl::detail::distance(&node);
  return result;
}

fcl::DistanceResultd ShapeDistance(const CollisionMesh::Impl& mesh, const Shape& s, const fcl::Transform3d& T,
                                   double relative_error) {
  return WithFclShape(s,
                      [&](const auto& shape) { return MeshShapeDistance(mesh, shape, T, relative_error); });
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

HandCollision::HandCollision(const HandModel& hand, const CollisionMesh& object)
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

LinkDistance HandCollision::PointDistance(const Eigen::Vector3d& point) const {
  return object_.PointDistance(point);
}

LinkDistance CollisionMesh::PointDistance(const Eigen::Vector3d& point) const {
  // A point is a capsule of no length: the traversal with the closed-form segment–triangle leaf test. (FCL's
  // generic distance with a tiny sphere for the point went through GJK, which reported a collision with a
  // nonsense nearest point for every query on some decimated meshes: a point 7 cm off a 6 × 8 × 12 cm box's
  // 3000-face mesh read "colliding".)
  constexpr double kRadius = 1e-9;
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.translation() = point;
  const fcl::DistanceResultd result = MeshShapeDistance(*impl_, fcl::Capsuled(kRadius, 0.0), T, 0.0);
  LinkDistance d;
  d.distance_m = std::max(0.0, result.min_distance + kRadius);
  d.colliding = result.min_distance <= 0.0;
  d.point_on_object = result.nearest_points[0];
  d.point_on_link = point;
  d.face = result.b1;
  return d;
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
