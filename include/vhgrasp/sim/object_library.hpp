#pragma once
/// \file
/// Object meshes for simulation: loaded from any file assimp reads, unit-checked, cheaply repaired and
/// measured (volume, centroid, watertightness).

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "vhgrasp/core/triangle_mesh.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"

namespace vhgrasp::sim {

/// What Repair changed.
struct RepairReport {
  long long merged_vertices = 0;        ///< vertices joined into an earlier one at the same position
  long long degenerate_faces = 0;       ///< faces dropped for a repeated vertex or zero area
  long long duplicate_faces = 0;        ///< faces dropped for using the same three vertices as an earlier one
  long long flipped_faces = 0;          ///< faces turned to agree with their neighbours / to face outward
  long long orientation_conflicts = 0;  ///< edges whose faces could not be made to agree (non-orientable)
  long long unused_vertices = 0;        ///< vertices no face uses, dropped
  int components = 0;                   ///< connected components (through shared edges and vertices)
};

/// A mesh ready for the simulator: repaired, in metres, in its file's own frame.
struct SimObject {
  std::string name;              ///< file stem, or the name given to Prepare
  std::filesystem::path source;  ///< the file it came from (empty when built in memory)
  TriangleMesh mesh;             ///< repaired and scaled [m]
  double scale = 1.0;            ///< factor applied to the stored coordinates
  double volume_m3 = 0.0;        ///< enclosed volume (divergence theorem; approximate when not watertight)
  Eigen::Vector3d centroid_m = Eigen::Vector3d::Zero();  ///< volume centroid (area centroid if volume ~ 0)
  Eigen::Vector3d extent_m = Eigen::Vector3d::Zero();    ///< axis-aligned bounding-box sides
  bool watertight = false;    ///< closed, 2-manifold and consistently oriented (meshing::IsWatertight)
  meshing::EdgeReport edges;  ///< after repair
  RepairReport repair;
  std::vector<std::string> notes;  ///< what a user should know (holes, non-manifold edges, ...)
  std::string Report() const;
};

/// Loads and prepares object meshes (design §3 `sim`). Stateless: Load and Prepare are const and thread-safe.
///
/// Units are checked, not guessed: with scale = 0 a mesh whose largest side is outside [min_extent_m,
/// max_extent_m] is refused with the factor that would probably fix it (a 250-unit mug is in millimetres).
/// Repairs are the cheap ones: duplicate vertices merged (textured OBJ files split vertices along UV seams),
/// degenerate and duplicate faces dropped, faces oriented consistently across manifold edges, and each
/// component turned to enclose a positive volume. Small holes and a few non-manifold edges, as in real scans,
/// are kept and reported: ray casting and contacts need no closed mesh.
class ObjectLibrary {
 public:
  struct Options {
    /// Factor applied to the stored coordinates; 0: use them as metres after the unit check.
    double scale = 0.0;
    /// The unit check's range for the largest bounding-box side [m] (used when scale = 0).
    double min_extent_m = 0.01;
    double max_extent_m = 1.0;
    /// Vertices on open edges closer than this (after scaling) are merged [m]; 0 merges only identical
    /// positions (what a textured file's seams split). Vertices inside closed regions are never merged.
    /// (A file can hold distinct vertices at identical positions — YCB's 025_mug has 3 pairs — that an
    /// importer splitting seams cannot tell apart; welding them leaves a few boundary and non-manifold
    /// edges, which Report() names.)
    double merge_distance_m = 0.0;

    void Validate() const;
  };

  ObjectLibrary();
  explicit ObjectLibrary(Options options);
  const Options& options() const { return options_; }

  /// Reads a mesh file (io::ReadMesh) and prepares it. Throws IoError (unreadable) or FormatError naming the
  /// file and the problem: no faces, a non-finite vertex, nothing left after repair, implausible units.
  SimObject Load(const std::filesystem::path& path) const;
  /// Prepares an in-memory mesh; the same checks, reported as InvalidArgument naming `name`.
  SimObject Prepare(const TriangleMesh& mesh, const std::string& name) const;
  /// Every mesh file (.obj .stl .ply .off .dae .gltf .glb) directly in a folder, sorted by file name.
  /// Throws IoError when the folder does not exist or holds none.
  std::vector<SimObject> LoadDirectory(const std::filesystem::path& folder) const;

 private:
  SimObject PrepareImpl(const TriangleMesh& mesh, const std::string& name,
                        const std::filesystem::path& source) const;
  Options options_;
};

/// Every mesh file (.obj .stl .ply .off .dae .gltf .glb, any case) directly in a folder, sorted by file name.
/// Throws IoError when the folder does not exist or holds none.
std::vector<std::filesystem::path> MeshFilesIn(const std::filesystem::path& folder);

/// The cheap repairs of ObjectLibrary on their own: merges vertices on open edges closer than
/// merge_distance_m, drops
/// degenerate and duplicate faces and unused vertices, orients faces consistently and outward.
TriangleMesh RepairMesh(const TriangleMesh& mesh, double merge_distance_m, RepairReport* report = nullptr);

}  // namespace vhgrasp::sim
