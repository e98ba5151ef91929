#pragma once
/// \file
/// TriangleMesh: an indexed triangle mesh with an optional per-vertex scalar (design §4).

#include <Eigen/Core>
#include <string>
#include <vector>

namespace vhgrasp {

/// Indexed triangles, counter-clockwise seen from outside (outward normals by the right-hand rule), metres.
struct TriangleMesh {
  Eigen::Matrix3Xf vertices;             ///< 3 × V positions [m]
  Eigen::Matrix3Xi faces;                ///< 3 × F vertex indices
  Eigen::VectorXf vertex_scalar;         ///< V values (for example the GP variance), or empty
  std::string scalar_name = "variance";  ///< name of vertex_scalar in files (PLY property name)

  Eigen::Index num_vertices() const { return vertices.cols(); }
  Eigen::Index num_faces() const { return faces.cols(); }
  bool has_scalar() const { return vertex_scalar.size() != 0; }

  /// A mesh from vertex and face lists (as mesh builders collect them).
  static TriangleMesh FromLists(const std::vector<Eigen::Vector3f>& vertices,
                                const std::vector<Eigen::Vector3i>& faces);

  /// Throws InvalidArgument when a face index is out of range or vertex_scalar has the wrong size.
  void Validate() const;
};

}  // namespace vhgrasp
