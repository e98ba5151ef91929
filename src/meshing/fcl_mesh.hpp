#pragma once
// The FCL side of meshing::CollisionMesh, shared by its point queries and the hand's link queries
// (src/hand/collision.cpp): the hierarchy, and the mesh-shape distance traversal with a closed-form capsule
// leaf.

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/detail/gjk_solver_indep.h>
#include <fcl/narrowphase/detail/traversal/distance/mesh_shape_distance_traversal_node.h>
#include <fcl/narrowphase/distance.h>

#include <limits>
#include <memory>
#include <optional>
#include <type_traits>

#include "vhgrasp/core/closest_points.hpp"
#include "vhgrasp/meshing/collision_mesh.hpp"

namespace vhgrasp::meshing {

struct CollisionMesh::Impl {
  TriangleMesh mesh;
  Eigen::Matrix3Xd normals;
  std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> bvh;
  /// The mesh as a collision object at the identity, made once: constructing one walks every vertex to
  /// compute its bounding box, which cost more than the queries themselves when done per query.
  std::shared_ptr<const fcl::CollisionObjectd> object;
};

namespace detail {

/// FCL's own GJK solver with two leaf tests replaced: a capsule (a sphere) against a triangle is the distance
/// between the capsule's segment (the sphere's centre) and the triangle, in closed form
/// (core/closest_points), less the radius. GJK took 2–3 µs per triangle for it here, and a finger near a
/// dense mesh visits hundreds of triangles per query.
struct LeafSolver : fcl::detail::GJKSolver_indep<double> {
  template <typename Shape>
  bool shapeTriangleDistance(const Shape& shape, const fcl::Transform3d& T_shape, const fcl::Vector3d& p1,
                             const fcl::Vector3d& p2, const fcl::Vector3d& p3, const fcl::Transform3d& T_mesh,
                             double* distance, fcl::Vector3d* on_shape, fcl::Vector3d* on_triangle) const {
    if constexpr (std::is_same_v<Shape, fcl::Capsuled> || std::is_same_v<Shape, fcl::Sphered>) {
      // A sphere too: FCL 0.7's sphere–triangle test returns the sphere's nearest point in the sphere's own
      // frame, not the query's (a fingertip touching at (−2, 0.4, 2) cm got (0.35, 0, −0.35) cm), which put
      // contact normals at mesh edges 45° off.
      ClosestPoints c;
      if constexpr (std::is_same_v<Shape, fcl::Capsuled>) {
        const Eigen::Vector3d half = T_shape.linear().col(2) * (0.5 * shape.lz);
        c = ClosestPointsSegmentTriangle(T_shape.translation() - half, T_shape.translation() + half,
                                         T_mesh * p1, T_mesh * p2, T_mesh * p3);
      } else {
        c = ClosestPointsPointTriangle(T_shape.translation(), T_mesh * p1, T_mesh * p2, T_mesh * p3);
      }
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

/// The exact bounding volume of a capsule, a sphere or a box placed at T (nullopt for other shapes). FCL's
/// initialize() fits one to the shape's bound vertices by their covariance and an eigen-decomposition, for
/// every query: 36 vertices for a capsule, even for the zero-length one a point query is. The traversal
/// measures the shape's RSS (a rectangle swept by a sphere: FCL's To is its minimum corner, the rectangle
/// spans axis columns 0 and 1), so it is built here in closed form; the OBB is set for completeness.
template <typename Shape>
std::optional<fcl::OBBRSSd> ExactBoundingVolume(const Shape& shape, const fcl::Transform3d& T) {
  fcl::OBBRSSd bv;
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Vector3d c = T.translation();
  bv.obb.To = c;
  bv.obb.axis = R;
  if constexpr (std::is_same_v<Shape, fcl::Capsuled>) {
    // The segment along the capsule's z, swept by its radius: a rectangle of lz × 0.
    bv.obb.extent = Eigen::Vector3d(shape.radius, shape.radius, 0.5 * shape.lz + shape.radius);
    bv.rss.axis.col(0) = R.col(2);
    bv.rss.axis.col(1) = R.col(0);
    bv.rss.axis.col(2) = R.col(1);
    bv.rss.To = c - 0.5 * shape.lz * R.col(2);
    bv.rss.l[0] = shape.lz;
    bv.rss.l[1] = 0.0;
    bv.rss.r = shape.radius;
  } else if constexpr (std::is_same_v<Shape, fcl::Sphered>) {
    bv.obb.extent = Eigen::Vector3d::Constant(shape.radius);
    bv.rss.axis = R;
    bv.rss.To = c;
    bv.rss.l[0] = bv.rss.l[1] = 0.0;
    bv.rss.r = shape.radius;
  } else if constexpr (std::is_same_v<Shape, fcl::Boxd>) {
    // The rectangle spans the two longest sides, the sphere's radius is half the shortest.
    bv.obb.extent = 0.5 * shape.side;
    int thin = 0;
    shape.side.minCoeff(&thin);
    const int u = (thin + 1) % 3, v = (thin + 2) % 3;  // (u, v, thin) is right-handed
    bv.rss.axis.col(0) = R.col(u);
    bv.rss.axis.col(1) = R.col(v);
    bv.rss.axis.col(2) = R.col(thin);
    bv.rss.To = c - 0.5 * shape.side(u) * R.col(u) - 0.5 * shape.side(v) * R.col(v);
    bv.rss.l[0] = shape.side(u);
    bv.rss.l[1] = shape.side(v);
    bv.rss.r = 0.5 * shape.side(thin);
  } else {
    return std::nullopt;
  }
  return bv;
}

/// Distance between the mesh (at the identity) and one shape, by FCL's OBBRSS traversal with LeafSolver.
/// relative_error = e > 0 lets the search skip every subtree whose bounding volume is at least
/// min_distance / (1 + e) away, so the reported d satisfies d / (1 + e) ≤ true ≤ d. (FCL's request carries
/// rel_err and abs_err but its mesh–shape initialize() leaves them at 0 in the node, and the node prunes only
/// when both tolerances allow it, so they are set on the node here, abs_err at infinity.)
/// upper_bound: only triangles nearer than it are looked for (every subtree at least that far is skipped);
/// when there is none, the result keeps min_distance = upper_bound and b1 = −1. Within it the answer is the
/// unbounded query's.
template <typename Shape>
fcl::DistanceResultd MeshShapeDistance(const CollisionMesh::Impl& mesh, const Shape& shape,
                                       const fcl::Transform3d& T_shape, double relative_error,
                                       double upper_bound = std::numeric_limits<double>::infinity()) {
  const LeafSolver solver;
  const fcl::DistanceRequestd request(/*enable_nearest_points=*/true);
  fcl::DistanceResultd result;
  fcl::detail::MeshShapeDistanceTraversalNodeOBBRSS<Shape, LeafSolver> node;
  if (const auto bv = ExactBoundingVolume(shape, T_shape)) {
    // What initialize() sets (fcl 0.7's setupMeshShapeDistanceOrientedNode), less its bounding-volume fit.
    node.request = request;
    node.result = &result;
    node.model1 = mesh.bvh.get();
    node.tf1 = fcl::Transform3d::Identity();
    node.model2 = &shape;
    node.tf2 = T_shape;
    node.nsolver = &solver;
    node.model2_bv = *bv;
    node.vertices = mesh.bvh->vertices;
    node.tri_indices = mesh.bvh->tri_indices;
  } else {
    fcl::detail::initialize(node, *mesh.bvh, fcl::Transform3d::Identity(), shape, T_shape, &solver, request,
                            result);
  }
  if (relative_error > 0.0) {
    node.rel_err = relative_error;
    node.abs_err = std::numeric_limits<double>::infinity();
  }
  // The traversal keeps a triangle only when it is nearer than result.min_distance and skips subtrees no
  // nearer: starting it at the bound is the bound.
  if (upper_bound < result.min_distance) result.min_distance = upper_bound;
  fcl::detail::distance(&node);
  return result;
}

}  // namespace detail
}  // namespace vhgrasp::meshing
