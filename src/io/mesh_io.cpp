#include "vhgrasp/io/mesh_io.hpp"

#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "text_parse.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/io/atomic_write.hpp"

namespace vhgrasp::io {
namespace fs = std::filesystem;

namespace {

void AppendNode(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent,
                std::vector<Eigen::Vector3f>& vertices, std::vector<Eigen::Vector3i>& faces) {
  const aiMatrix4x4 transform = parent * node.mTransformation;
  for (unsigned m = 0; m < node.mNumMeshes; ++m) {
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[m]];
    if (!(mesh.mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    const int base = static_cast<int>(vertices.size());
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D p = transform * mesh.mVertices[v];
      vertices.emplace_back(p.x, p.y, p.z);
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines (aiProcess_SortByPType keeps them apart)
      faces.emplace_back(base + static_cast<int>(face.mIndices[0]), base + static_cast<int>(face.mIndices[1]),
                         base + static_cast<int>(face.mIndices[2]));
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c)
    AppendNode(scene, *node.mChildren[c], transform, vertices, faces);
}

/// Viridis colour map (matplotlib's, sampled at 9 points) at t in [0, 1].
Eigen::Vector4f Viridis(float t) {
  static const std::array<Eigen::Vector3f, 9> kStops = {
      Eigen::Vector3f(0.267F, 0.005F, 0.329F), Eigen::Vector3f(0.282F, 0.140F, 0.458F),
      Eigen::Vector3f(0.253F, 0.265F, 0.530F), Eigen::Vector3f(0.206F, 0.372F, 0.553F),
      Eigen::Vector3f(0.164F, 0.471F, 0.558F), Eigen::Vector3f(0.128F, 0.567F, 0.551F),
      Eigen::Vector3f(0.135F, 0.659F, 0.518F), Eigen::Vector3f(0.478F, 0.821F, 0.318F),
      Eigen::Vector3f(0.993F, 0.906F, 0.144F)};
  const float x = std::clamp(t, 0.0F, 1.0F) * static_cast<float>(kStops.size() - 1);
  const auto i = std::min(static_cast<std::size_t>(x), kStops.size() - 2);
  const float a = x - static_cast<float>(i);
  Eigen::Vector4f rgba;
  rgba << (1.0F - a) * kStops[i] + a * kStops[i + 1], 1.0F;
  return rgba;
}

template <typename T>
void WriteLittleEndian(std::ofstream& out, T value) {
  static_assert(std::endian::native == std::endian::little, "the PLY writer assumes a little-endian host");
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}

}  // namespace

TriangleMesh ReadMesh(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(path, "no such file");
  if (fs::is_directory(path, ec)) throw IoError(path, "is a folder, not a file");
  if (fs::file_size(path, ec) == 0) throw FormatError(path, "", "file is empty");
  // assimp gets the canonical path: it failed ("File read error") on a valid OBJ named through
  // "a/b/../../../shared/…" while reading the same file by its plain path.
  fs::path resolved = fs::weakly_canonical(path, ec);
  if (ec) resolved = path;
  Assimp::Importer importer;
  // Read, check the face indices, post-process after: assimp's post-processing crashed (SIGSEGV) on malformed
  // binary PLY files (truncated, face indices past the vertices) that its loader had accepted. (assimp's own
  // aiProcess_ValidateDataStructure also refuses valid inputs we read, e.g. a points-only OBJ.)
  const aiScene* scene = importer.ReadFile(resolved.string(), 0);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw FormatError(path, "", std::string("assimp cannot read the mesh: ") + importer.GetErrorString());
  }
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh& mesh = *scene->mMeshes[m];
    if (mesh.mNumVertices > 0 && mesh.mVertices == nullptr) {
      throw FormatError(path, "mesh " + std::to_string(m), "vertices declared but missing");
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      for (unsigned k = 0; k < face.mNumIndices; ++k) {
        if (face.mIndices == nullptr || face.mIndices[k] >= mesh.mNumVertices) {
          throw FormatError(path, "mesh " + std::to_string(m) + ", face " + std::to_string(f),
                            "vertex index " + (face.mIndices ? std::to_string(face.mIndices[k]) : "missing") +
                                " beyond the " + std::to_string(mesh.mNumVertices) + " vertices");
        }
      }
    }
  }
  scene = importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                       aiProcess_SortByPType);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw FormatError(path, "", std::string("assimp cannot process the mesh: ") + importer.GetErrorString());
  }
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> faces;
  AppendNode(*scene, *scene->mRootNode, aiMatrix4x4(), vertices, faces);
  if (faces.empty()) {
    throw FormatError(path, "",
                      "the mesh has no triangle faces (" + std::to_string(vertices.size()) + " vertices, " +
                          std::to_string(scene->mNumMeshes) + " meshes)");
  }
  TriangleMesh mesh = TriangleMesh::FromLists(vertices, faces);
  for (Eigen::Index i = 0; i < mesh.vertices.cols(); ++i) {
    if (!mesh.vertices.col(i).allFinite()) {
      throw FormatError(path, "vertex " + std::to_string(i), "non-finite coordinate");
    }
  }
  return mesh;
}

void WriteMeshPly(const fs::path& path, const TriangleMesh& mesh) {
  mesh.Validate();
  WriteFileAtomically(path, [&](const fs::path& temporary) {
    std::ofstream out(temporary, std::ios::binary);
    if (!out) throw IoError(temporary, "cannot open for writing");
    out << "ply\nformat binary_little_endian 1.0\ncomment written by vhgrasp\n"
        << "element vertex " << mesh.num_vertices() << "\n"
        << "property float x\nproperty float y\nproperty float z\n";
    if (mesh.has_scalar()) out << "property float " << mesh.scalar_name << "\n";
    out << "element face " << mesh.num_faces() << "\nproperty list uchar int vertex_indices\nend_header\n";
    for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v) {
      for (int a = 0; a < 3; ++a) WriteLittleEndian(out, mesh.vertices(a, v));
      if (mesh.has_scalar()) WriteLittleEndian(out, mesh.vertex_scalar(v));
    }
    for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
      WriteLittleEndian(out, std::uint8_t{3});
      for (int a = 0; a < 3; ++a) WriteLittleEndian(out, static_cast<std::int32_t>(mesh.faces(a, f)));
    }
    out.flush();
    if (!out) throw IoError(path, "write failed (disk full?)");
  });
}

void WriteMesh(const fs::path& path, const TriangleMesh& mesh) {
  const std::string ext = detail::LowerExtension(path);
  if (ext == ".ply") {
    WriteMeshPly(path, mesh);
  } else if (ext == ".glb") {
    SceneExport scene;
    scene.AddMeshColoredByScalar(path.stem().string(), mesh);
    scene.WriteGlb(path);
  } else {
    throw InvalidArgument("WriteMesh: " + path.string() + ": expected a .ply or .glb file name");
  }
}

void SceneExport::AddMesh(const std::string& name, const TriangleMesh& mesh, const Eigen::Vector4f& rgba) {
  mesh.Validate();
  items_.push_back({name, mesh.vertices, mesh.faces, rgba.replicate(1, mesh.num_vertices())});
}

void SceneExport::AddMeshColoredByScalar(const std::string& name, const TriangleMesh& mesh) {
  if (!mesh.has_scalar()) {
    AddMesh(name, mesh, Eigen::Vector4f(0.7F, 0.7F, 0.7F, 1.0F));
    return;
  }
  mesh.Validate();
  Item item{name, mesh.vertices, mesh.faces, Eigen::Matrix4Xf(4, mesh.num_vertices())};
  const float lo = mesh.vertex_scalar.minCoeff();
  const float span = std::max(mesh.vertex_scalar.maxCoeff() - lo, 1e-12F);
  for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v)
    item.colors.col(v) = Viridis((mesh.vertex_scalar(v) - lo) / span);
  items_.push_back(std::move(item));
}

void SceneExport::AddPoints(const std::string& name, const PointCloud& cloud, const Eigen::Vector4f& rgba) {
  cloud.Validate();
  Item item{name, cloud.points, Eigen::Matrix3Xi(), rgba.replicate(1, cloud.size())};
  if (cloud.has_colors()) {
    item.colors.topRows<3>() = cloud.colors.cast<float>() / 255.0F;
  }
  items_.push_back(std::move(item));
}

void SceneExport::WriteGlb(const fs::path& path) const {
  if (items_.empty())
    throw InvalidArgument("SceneExport::WriteGlb: " + path.string() + ": nothing to export");
  // aiScene's destructor frees every array below.
  auto scene = std::make_unique<aiScene>();
  const auto n = static_cast<unsigned>(items_.size());
  scene->mRootNode = new aiNode("vhgrasp");
  scene->mRootNode->mNumMeshes = n;
  scene->mRootNode->mMeshes = new unsigned[n];
  scene->mNumMeshes = n;
  scene->mMeshes = new aiMesh*[n];
  scene->mNumMaterials = n;
  scene->mMaterials = new aiMaterial*[n];
  for (unsigned i = 0; i < n; ++i) {
    const Item& item = items_[i];
    auto* material = new aiMaterial();
    const aiString material_name(item.name);
    material->AddProperty(&material_name, AI_MATKEY_NAME);
    const aiColor4D white(1.0F, 1.0F, 1.0F, 1.0F);
    material->AddProperty(&white, 1, AI_MATKEY_BASE_COLOR);
    material->AddProperty(&white, 1, AI_MATKEY_COLOR_DIFFUSE);
    scene->mMaterials[i] = material;

    auto* mesh = new aiMesh();
    mesh->mName = aiString(item.name);
    mesh->mMaterialIndex = i;
    const auto nv = static_cast<unsigned>(item.vertices.cols());
    mesh->mNumVertices = nv;
    mesh->mVertices = new aiVector3D[nv];
    mesh->mColors[0] = new aiColor4D[nv];
    for (unsigned v = 0; v < nv; ++v) {
      mesh->mVertices[v] = aiVector3D(item.vertices(0, v), item.vertices(1, v), item.vertices(2, v));
      mesh->mColors[0][v] =
          aiColor4D(item.colors(0, v), item.colors(1, v), item.colors(2, v), item.colors(3, v));
    }
    const bool points = item.faces.cols() == 0;
    const unsigned nf = points ? nv : static_cast<unsigned>(item.faces.cols());
    mesh->mNumFaces = nf;
    mesh->mFaces = new aiFace[nf];
    mesh->mPrimitiveTypes = points ? aiPrimitiveType_POINT : aiPrimitiveType_TRIANGLE;
    for (unsigned f = 0; f < nf; ++f) {
      aiFace& face = mesh->mFaces[f];
      face.mNumIndices = points ? 1 : 3;
      face.mIndices = new unsigned[face.mNumIndices];
      for (unsigned k = 0; k < face.mNumIndices; ++k) {
        face.mIndices[k] = points ? f : static_cast<unsigned>(item.faces(static_cast<Eigen::Index>(k), f));
      }
    }
    scene->mMeshes[i] = mesh;
    scene->mRootNode->mMeshes[i] = i;
  }
  WriteFileAtomically(path, [&](const fs::path& temporary) {
    Assimp::Exporter exporter;
    if (exporter.Export(scene.get(), "glb2", temporary.string()) != aiReturn_SUCCESS) {
      throw IoError(path, std::string("assimp cannot export glTF: ") + exporter.GetErrorString());
    }
  });
}

}  // namespace vhgrasp::io
