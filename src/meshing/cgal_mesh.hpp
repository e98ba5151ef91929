#pragma once
// Private: converting between TriangleMesh and CGAL's Surface_mesh (only the CGAL translation units include
// this).

#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>

#include <array>
#include <string>
#include <vector>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/triangle_mesh.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"

namespace vhgrasp::meshing::detail {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;

/// Throws InvalidArgument, prefixed with who, unless mesh is a closed, consistently oriented 2-manifold with
/// one component (what CGAL's decimation and skeletonization require).
inline void RequireClosedSingleComponent(const TriangleMesh& mesh, const std::string& who) {
  const EdgeReport edges = AnalyzeEdges(mesh);
  if (mesh.num_faces() == 0 || edges.boundary_edges > 0 || edges.nonmanifold_edges > 0 ||
      edges.misoriented_edges > 0) {
    throw InvalidArgument(who + ": the mesh is not closed (" + std::to_string(mesh.num_faces()) + " faces, " +
                          std::to_string(edges.boundary_edges) + " boundary, " +
                          std::to_string(edges.nonmanifold_edges) + " non-manifold, " +
                          std::to_string(edges.misoriented_edges) +
                          " misoriented edges); it needs a closed 2-manifold");
  }
  std::vector<int> labels;
  const int components = ConnectedComponents(mesh, labels);
  if (components != 1) {
    throw InvalidArgument(who + ": the mesh has " + std::to_string(components) +
                          " components; it needs exactly one");
  }
}

/// The faces of mesh as a Surface_mesh; only vertices used by a face are taken. Throws InvalidArgument when a
/// face would make a non-manifold vertex.
inline SurfaceMesh ToSurfaceMesh(const TriangleMesh& mesh, const std::string& who) {
  SurfaceMesh m;
  std::vector<SurfaceMesh::Vertex_index> index(static_cast<std::size_t>(mesh.num_vertices()),
                                               SurfaceMesh::null_vertex());
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    std::array<SurfaceMesh::Vertex_index, 3> v;
    for (int k = 0; k < 3; ++k) {
      const int i = mesh.faces(k, f);
      auto& vi = index[static_cast<std::size_t>(i)];
      if (vi == SurfaceMesh::null_vertex()) {
        const Eigen::Vector3f p = mesh.vertices.col(i);
        vi = m.add_vertex(Point(p.x(), p.y(), p.z()));
      }
      v[static_cast<std::size_t>(k)] = vi;
    }
    if (m.add_face(v[0], v[1], v[2]) == SurfaceMesh::null_face()) {
      throw InvalidArgument(who + ": face " + std::to_string(f) + " makes a non-manifold vertex");
    }
  }
  return m;
}

/// A garbage-free Surface_mesh as a TriangleMesh (vertex i = vertex index i).
inline TriangleMesh FromSurfaceMesh(const SurfaceMesh& m) {
  TriangleMesh out;
  out.vertices.resize(3, static_cast<Eigen::Index>(m.number_of_vertices()));
  for (const auto v : m.vertices()) {
    const Point& p = m.point(v);
    out.vertices.col(static_cast<Eigen::Index>(static_cast<std::size_t>(v))) =
        Eigen::Vector3f(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
  }
  out.faces.resize(3, static_cast<Eigen::Index>(m.number_of_faces()));
  Eigen::Index f = 0;
  for (const auto face : m.faces()) {
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(m.halfedge(face), m)) {
      out.faces(k++, f) = static_cast<int>(static_cast<std::size_t>(v));
    }
    ++f;
  }
  return out;
}

}  // namespace vhgrasp::meshing::detail
