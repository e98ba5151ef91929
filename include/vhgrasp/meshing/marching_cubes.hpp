#pragma once
/// \file
/// S4 surface: the 0-level set of an implicit function (a GPIS) as a closed, outward-facing triangle mesh.

#include <Eigen/Geometry>
#include <functional>
#include <optional>
#include <string>

#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/core/timer.hpp"
#include "vhgrasp/core/triangle_mesh.hpp"
#include "vhgrasp/gpis/gpis.hpp"

namespace vhgrasp::meshing {

/// A scalar field evaluated at many points at once; f > 0 inside, f < 0 outside (design §2).
using BatchField = std::function<void(const Eigen::Matrix3Xd& points, Eigen::VectorXd& values)>;

struct MeshingResult {
  TriangleMesh
      mesh;  ///< the largest component (or all, see Options); vertex_scalar = GP variance when meshing a GPIS
  int components = 0;         ///< components found before keeping the largest
  long long evaluations = 0;  ///< field evaluations at grid vertices
  Eigen::Vector3i grid_vertices = Eigen::Vector3i::Zero();
  Eigen::AlignedBox3d box;  ///< the sampled region [m]
  Timings timings;
  std::string Report() const;
};

/// Marching cubes, with every cube split into the six tetrahedra of its Kuhn (Freudenthal) triangulation
/// around the diagonal (0,0,0)–(1,1,1). Neighbouring cubes split their shared face along the same diagonal,
/// so the tetrahedra form one simplicial complex and no cube configuration is ambiguous: the surface is
/// closed and 2-manifold wherever the grid's border is outside (Doi & Koide 1991; Treece et al. 1999). The
/// price is about twice the triangles of the 15-case table. Triangles face outward (toward f < 0). Surface
/// tracking (the fast path) evaluates only cells reached from seed cells through cells the surface crosses;
/// the full-grid path evaluates every vertex and is its oracle. Both emit identical meshes for the components
/// the seeds reach. Const and stateless: thread-safe.
class MarchingCubes {
 public:
  struct Options {
    /// Grid spacing [m].
    double resolution_m = 0.005;
    /// Margin around the observations' bounding sphere [m]; 0: half the object radius plus two cells. The
    /// grid grows (up to 3 times, by half) when the surface reaches its border.
    double margin_m = 0.0;
    /// true: surface tracking from seeds (fast); false: every grid vertex (the oracle).
    bool track_surface = true;
    /// Refuse grids with more vertices than this (memory: 8 bytes each).
    long long max_grid_vertices = 20'000'000;
    /// Keep only the largest component (the planners need one closed surface); false keeps every component.
    bool keep_largest_component = true;
    /// Only what lies above this plane (n, d), n·p + d > 0 with n unit, in the field's frame, is solid: the
    /// field becomes min(f, 50 m⁻¹ · (n·p + d)), so the surface is cut there and closed by a flat cap. The
    /// pipeline gives the table (nothing of the object is below it; a one-view GPIS extends under it).
    std::optional<Eigen::Vector4d> solid_above;
    /// Run(model) only: the GP variance at every vertex (vertex_scalar). It costs O(rows²) per vertex, most
    /// of the meshing of a scene's GPIS (785 of 895 ms, tabletop_box_cylinder, 2026-12-17); false leaves
    /// vertex_scalar empty, for callers that do not read it.
    bool vertex_variance = true;

    void Validate() const;
  };

  MarchingCubes();
  explicit MarchingCubes(Options options);
  const Options& options() const { return options_; }

  /// Meshes a fitted GPIS around its surface observations, seeded at them, with the GP variance per vertex
  /// (unless Options::vertex_variance is false).
  /// Throws Error when the surface still reaches the grid's border after growing it, or the grid is too
  /// large. pool: runs the GPIS evaluations (none: the calling thread); the mesh does not depend on it.
  MeshingResult Run(const gpis::Model& model, const ThreadPool* pool = nullptr) const;

  /// Meshes field over box. seeds: points on or near the surface (used when tracking). Throws Error when the
  /// surface reaches the box's border (the mesh could not close).
  MeshingResult Run(const BatchField& field, const Eigen::AlignedBox3d& box,
                    const Eigen::Matrix3Xd& seeds) const;

 private:
  Options options_;
};

}  // namespace vhgrasp::meshing
