#pragma once
/// \file
/// Mesh files: any format assimp reads; PLY with a per-vertex scalar and binary glTF (.glb) written.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "vhgrasp/core/point_cloud.hpp"
#include "vhgrasp/core/triangle_mesh.hpp"

namespace vhgrasp::io {

/// Reads a triangle mesh with assimp (OBJ, STL, PLY, DAE, glTF/GLB, ...). All meshes of the file are merged,
/// with their node transforms applied; polygons are triangulated, identical vertices joined, points and lines
/// dropped. Units are kept as stored. Throws IoError for a missing file, FormatError when assimp cannot parse
/// it or it holds no triangle.
TriangleMesh ReadMesh(const std::filesystem::path& path);

/// Writes a binary little-endian PLY mesh; the per-vertex scalar, when present, becomes a float vertex
/// property named mesh.scalar_name. Atomic.
void WriteMeshPly(const std::filesystem::path& path, const TriangleMesh& mesh);

/// Writes a mesh by extension: .ply (WriteMeshPly) or .glb (one mesh, coloured by its scalar when it has
/// one).
void WriteMesh(const std::filesystem::path& path, const TriangleMesh& mesh);

/// A small scene of meshes and point sets for visual inspection, written as one binary glTF (.glb) with
/// assimp.
class SceneExport {
 public:
  /// A mesh in one colour (RGBA in [0, 1]).
  void AddMesh(const std::string& name, const TriangleMesh& mesh, const Eigen::Vector4f& rgba);
  /// A mesh coloured per vertex by its scalar (viridis map over the scalar's range; grey when it has none).
  void AddMeshColoredByScalar(const std::string& name, const TriangleMesh& mesh);
  /// Points in one colour, or in their own colours when the cloud has them.
  void AddPoints(const std::string& name, const PointCloud& cloud, const Eigen::Vector4f& rgba);

  std::size_t size() const { return items_.size(); }
  /// Writes the scene to path (.glb). Atomic. Throws IoError when assimp cannot export.
  void WriteGlb(const std::filesystem::path& path) const;

 private:
  struct Item {
    std::string name;
    Eigen::Matrix3Xf vertices;
    Eigen::Matrix3Xi faces;   ///< empty for a point set
    Eigen::Matrix4Xf colors;  ///< one RGBA column per vertex
  };
  std::vector<Item> items_;
};

}  // namespace vhgrasp::io
