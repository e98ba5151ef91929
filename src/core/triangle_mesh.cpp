#include "vhgrasp/core/triangle_mesh.hpp"

#include <string>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp {

TriangleMesh TriangleMesh::FromLists(const std::vector<Eigen::Vector3f>& vertices,
                                     const std::vector<Eigen::Vector3i>& faces) {
  TriangleMesh mesh;
  mesh.vertices.resize(3, static_cast<Eigen::Index>(vertices.size()));
  for (std::size_t i = 0; i < vertices.size(); ++i)
    mesh.vertices.col(static_cast<Eigen::Index>(i)) = vertices[i];
  mesh.faces.resize(3, static_cast<Eigen::Index>(faces.size()));
  for (std::size_t i = 0; i < faces.size(); ++i) mesh.faces.col(static_cast<Eigen::Index>(i)) = faces[i];
  return mesh;
}

void TriangleMesh::Validate() const {
  for (Eigen::Index f = 0; f < faces.cols(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int v = faces(k, f);
      if (v < 0 || v >= vertices.cols()) {
        throw InvalidArgument("TriangleMesh: face " + std::to_string(f) + " names vertex " +
                              std::to_string(v) + "; must be in [0, " + std::to_string(vertices.cols()) +
                              ")");
      }
    }
  }
  if (has_scalar() && vertex_scalar.size() != vertices.cols()) {
    throw InvalidArgument("TriangleMesh::vertex_scalar has " + std::to_string(vertex_scalar.size()) +
                          " entries; must be 0 or one per vertex (" + std::to_string(vertices.cols()) + ")");
  }
}

}  // namespace vhgrasp
