#pragma once
/// \file
/// Triangle-mesh checks and measures: watertightness, area, signed volume, connected components.

#include <Eigen/Core>
#include <vector>

#include "vhgrasp/core/triangle_mesh.hpp"

namespace vhgrasp::meshing {

/// Edge statistics of a mesh.
struct EdgeReport {
  long long edges = 0;              ///< distinct undirected edges
  long long boundary_edges = 0;     ///< used by one face
  long long nonmanifold_edges = 0;  ///< used by more than two faces
  long long misoriented_edges = 0;  ///< used twice in the same direction (inconsistent orientation)
};

EdgeReport AnalyzeEdges(const TriangleMesh& mesh);
/// Closed, 2-manifold along its edges and consistently oriented: every edge in exactly two faces, once each
/// way.
bool IsWatertight(const TriangleMesh& mesh);
/// V − E + F (2 for a closed surface of genus 0), counting only vertices used by a face.
long long EulerCharacteristic(const TriangleMesh& mesh);
/// Total triangle area [m²].
double Area(const TriangleMesh& mesh);
/// Signed enclosed volume by the divergence theorem [m³]; > 0 when the faces face outward.
double SignedVolume(const TriangleMesh& mesh);
/// Volume centroid of a closed mesh (divergence theorem) [m]; throws InvalidArgument when the volume is ~0.
Eigen::Vector3d VolumeCentroid(const TriangleMesh& mesh);
/// Area-weighted centroid of the surface [m] (for open sheets, which enclose no volume); throws
/// InvalidArgument when the area is 0.
Eigen::Vector3d AreaCentroid(const TriangleMesh& mesh);
/// Generalized winding number of a point with respect to the mesh (sum of the faces' signed solid angles /
/// 4π; Jacobson et al., SIGGRAPH 2013): ≈ 1 inside a closed outward-facing mesh, ≈ 0 outside, and a graceful
/// value in between for meshes with small holes. O(faces).
double WindingNumber(const TriangleMesh& mesh, const Eigen::Vector3d& point);
/// Component label (0-based) of every face, faces connected through shared vertices; returns the count.
int ConnectedComponents(const TriangleMesh& mesh, std::vector<int>& face_labels);
/// The component with the most faces, unused vertices dropped (vertex scalars kept along).
TriangleMesh LargestComponent(const TriangleMesh& mesh);

}  // namespace vhgrasp::meshing
