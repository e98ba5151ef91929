#pragma once
/// \file
/// A triangle mesh prepared once for distance and collision queries (an FCL OBBRSS bounding-volume
/// hierarchy), with its face normals: the object side of the hand's queries (hand/collision.hpp) and the
/// distances the simulator measures.

#include <Eigen/Core>
#include <limits>
#include <memory>

#include "vhgrasp/core/triangle_mesh.hpp"

namespace vhgrasp::meshing {

/// The nearest point of a mesh's surface to a query point.
struct SurfaceDistance {
  double distance_m = 0.0;  ///< unsigned: a point inside a closed mesh has a positive distance too
  Eigen::Vector3d point_on_mesh = Eigen::Vector3d::Zero();
  int face = -1;  ///< the face point_on_mesh lies on
};

/// Immutable; queries from several threads are safe. Copies share the hierarchy.
class CollisionMesh {
 public:
  /// Throws InvalidArgument for a mesh without faces or with bad indices.
  explicit CollisionMesh(const TriangleMesh& mesh);
  ~CollisionMesh();
  CollisionMesh(const CollisionMesh&);
  CollisionMesh& operator=(const CollisionMesh&);

  const TriangleMesh& mesh() const;
  /// Unit normal of face f by the right-hand rule (outward for an outward-facing mesh); a zero-area face
  /// takes the mean of its corners' normals.
  Eigen::Vector3d FaceNormal(int face) const;
  /// Distance from a point to the surface, with the nearest surface point and its face. Thread-safe.
  /// With max_distance_m, only a surface nearer than that is looked for, which is far cheaper when the
  /// point is farther (the search skips every part of the mesh beyond it): nothing found gives
  /// face = −1 and distance_m = +∞; what is found is the unbounded query's answer.
  SurfaceDistance PointDistance(const Eigen::Vector3d& point,
                                double max_distance_m = std::numeric_limits<double>::infinity()) const;

  /// The FCL hierarchy (src/meshing/fcl_mesh.hpp), for the hand's link queries.
  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  std::shared_ptr<const Impl> impl_;
};

}  // namespace vhgrasp::meshing
