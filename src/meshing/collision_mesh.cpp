#include "vhgrasp/meshing/collision_mesh.hpp"

#include <fcl/geometry/shape/capsule.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "meshing/fcl_mesh.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::meshing {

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

SurfaceDistance CollisionMesh::PointDistance(const Eigen::Vector3d& point, double max_distance_m) const {
  // A point is a capsule of no length: the traversal with the closed-form segment–triangle leaf test. (FCL's
  // generic distance with a tiny sphere for the point went through GJK, which reported a collision with a
  // nonsense nearest point for every query on some decimated meshes: a point 7 cm off a 6 × 8 × 12 cm box's
  // 3000-face mesh read "colliding".)
  if (std::isnan(max_distance_m))
    throw InvalidArgument("CollisionMesh::PointDistance: max_distance_m is NaN");
  constexpr double kRadius = 1e-9;
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.translation() = point;
  const fcl::DistanceResultd result =
      detail::MeshShapeDistance(*impl_, fcl::Capsuled(kRadius, 0.0), T, 0.0, max_distance_m - kRadius);
  SurfaceDistance d;
  if (result.b1 < 0) {
    d.distance_m = std::numeric_limits<double>::infinity();
    return d;
  }
  d.distance_m = std::max(0.0, result.min_distance + kRadius);
  d.point_on_mesh = result.nearest_points[0];
  d.face = result.b1;
  return d;
}

}  // namespace vhgrasp::meshing
