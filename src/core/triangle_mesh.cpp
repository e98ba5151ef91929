#include "vhgrasp/core/triangle_mesh.hpp"

#include <string>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp {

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
