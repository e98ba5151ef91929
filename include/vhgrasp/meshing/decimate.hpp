#pragma once
/// \file
/// Coarsening a closed mesh to a face budget, keeping its triangles about equilateral.

#include "vhgrasp/core/triangle_mesh.hpp"

namespace vhgrasp::meshing {

/// A copy of mesh with at most max_faces faces (CGAL edge collapse: shortest edges first, merged at their
/// midpoints, so triangles stay about equilateral — what the skeleton's curvature flow and the closing's
/// distance queries want; quadric-error decimation leaves long slivers on flat and cylindrical parts). A mesh
/// already within the budget comes back with only its used vertices. The per-vertex scalar is dropped.
/// Throws InvalidArgument for max_faces < 4 or a mesh that is not a closed single-component 2-manifold.
/// Deterministic, thread-safe.
TriangleMesh Decimate(const TriangleMesh& mesh, int max_faces);

/// A closed, outward-facing, single-component 2-manifold copy of a mesh with a few defects (what a scan
/// cleaned of degenerate faces may be left with: a few open or non-manifold edges), so that Decimate takes
/// it: the faces as a polygon soup (CGAL: repaired, consistently oriented, vertices of non-manifold edges
/// split), borders stitched where that keeps it manifold, the holes left triangulated; the largest
/// component kept. A closed mesh comes back with the same faces. Throws InvalidArgument when the result is
/// still not closed (a mesh with large or many holes is not what this is for). Deterministic, thread-safe.
TriangleMesh ClosedCopy(const TriangleMesh& mesh);

}  // namespace vhgrasp::meshing
