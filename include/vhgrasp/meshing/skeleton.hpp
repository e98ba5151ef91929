#pragma once
/// \file
/// Mean-curvature-flow curve skeleton of a closed mesh (Tagliasacchi et al., SGP 2012, as implemented by
/// CGAL), for the skeleton planner (design §5).

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "vhgrasp/core/triangle_mesh.hpp"

namespace vhgrasp::meshing {

/// A curve skeleton: vertices, edges, and for each vertex the surface points that contracted onto it.
struct Skeleton {
  Eigen::Matrix3Xd vertices;               ///< in the mesh's frame [m]
  std::vector<std::pair<int, int>> edges;  ///< undirected, vertex indices
  Eigen::Matrix3Xd surface_points;         ///< vertices of the (decimated) mesh that was skeletonized
  std::vector<std::vector<int>> mapped;    ///< per skeleton vertex: indices into surface_points
  int skeletonized_faces = 0;              ///< faces of the mesh handed to CGAL after decimation

  /// Number of edges at each vertex: 1 endpoint, 2 segment, > 2 branch.
  std::vector<int> Degrees() const;
};

/// Decimates a copy of a closed, single-component mesh to at most max_faces (meshing::Decimate), then
/// extracts its mean-curvature-flow skeleton with CGAL's default parameters. Const, thread-safe.
class Skeletonizer {
 public:
  struct Options {
    /// Faces kept by decimation before skeletonizing (CGAL's flow takes ~1 s on 16 k faces); 0: no
    /// decimation.
    int max_faces = 2000;
    void Validate() const;
  };
  Skeletonizer();
  explicit Skeletonizer(Options options);

  /// Throws InvalidArgument when the mesh is not closed (boundary or non-manifold edges) or has several
  /// components — CGAL's preconditions — naming what it found; Error when CGAL fails.
  Skeleton Run(const TriangleMesh& mesh) const;

 private:
  Options options_;
};

}  // namespace vhgrasp::meshing
