#include "vhgrasp/meshing/mesh_utils.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Geometry>
#include <cstdint>
#include <numeric>
#include <unordered_map>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp::meshing {
namespace {

/// The three corners of face f, in double precision.
std::array<Eigen::Vector3d, 3> FaceCorners(const TriangleMesh& mesh, Eigen::Index f) {
  return {mesh.vertices.col(mesh.faces(0, f)).cast<double>(),
          mesh.vertices.col(mesh.faces(1, f)).cast<double>(),
          mesh.vertices.col(mesh.faces(2, f)).cast<double>()};
}

int Find(std::vector<int>& parent, int x) {
  while (parent[static_cast<std::size_t>(x)] != x) {
    parent[static_cast<std::size_t>(x)] =
        parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    x = parent[static_cast<std::size_t>(x)];
  }
  return x;
}

}  // namespace

EdgeReport AnalyzeEdges(const TriangleMesh& mesh) {
  // Per undirected edge: uses in the direction low → high and high → low.
  std::unordered_map<std::uint64_t, std::pair<int, int>> uses;
  uses.reserve(static_cast<std::size_t>(3 * mesh.num_faces()));
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const auto a = static_cast<std::uint32_t>(mesh.faces(k, f));
      const auto b = static_cast<std::uint32_t>(mesh.faces((k + 1) % 3, f));
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
      auto& u = uses[key];
      (a < b ? u.first : u.second)++;
    }
  }
  EdgeReport r;
  r.edges = static_cast<long long>(uses.size());
  for (const auto& [key, u] : uses) {
    const int total = u.first + u.second;
    if (total == 1) ++r.boundary_edges;
    if (total > 2) ++r.nonmanifold_edges;
    if (total == 2 && u.first != 1) ++r.misoriented_edges;
  }
  return r;
}

bool IsWatertight(const TriangleMesh& mesh) {
  if (mesh.num_faces() == 0) return false;
  const EdgeReport r = AnalyzeEdges(mesh);
  return r.boundary_edges == 0 && r.nonmanifold_edges == 0 && r.misoriented_edges == 0;
}

long long EulerCharacteristic(const TriangleMesh& mesh) {
  std::vector<char> used(static_cast<std::size_t>(mesh.num_vertices()), 0);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) used[static_cast<std::size_t>(mesh.faces(k, f))] = 1;
  }
  const long long v = std::count(used.begin(), used.end(), 1);
  return v - AnalyzeEdges(mesh).edges + mesh.num_faces();
}

double Area(const TriangleMesh& mesh) {
  double area = 0.0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const auto [a, b, c] = FaceCorners(mesh, f);
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

double SignedVolume(const TriangleMesh& mesh) {
  double six_v = 0.0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const auto [a, b, c] = FaceCorners(mesh, f);
    six_v += a.dot(b.cross(c));
  }
  return six_v / 6.0;
}

Eigen::Vector3d VolumeCentroid(const TriangleMesh& mesh) {
  // Each face and the origin span a tetrahedron of signed volume a·(b×c)/6 and centroid (a+b+c)/4.
  double six_v = 0.0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const auto [a, b, c] = FaceCorners(mesh, f);
    const double v = a.dot(b.cross(c));
    six_v += v;
    moment += v * (a + b + c) / 4.0;
  }
  if (!(std::abs(six_v) > 1e-18)) throw InvalidArgument("VolumeCentroid: the mesh encloses no volume");
  return moment / six_v;
}

Eigen::Vector3d AreaCentroid(const TriangleMesh& mesh) {
  double area = 0.0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const auto [a, b, c] = FaceCorners(mesh, f);
    const double w = 0.5 * (b - a).cross(c - a).norm();
    area += w;
    moment += w * (a + b + c) / 3.0;
  }
  if (!(area > 0.0)) throw InvalidArgument("AreaCentroid: the mesh has no area");
  return moment / area;
}

int ConnectedComponents(const TriangleMesh& mesh, std::vector<int>& face_labels) {
  std::vector<int> parent(static_cast<std::size_t>(mesh.num_vertices()));
  std::iota(parent.begin(), parent.end(), 0);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const int a = Find(parent, mesh.faces(0, f));
    for (int k = 1; k < 3; ++k) {
      const int b = Find(parent, mesh.faces(k, f));
      if (a != b) parent[static_cast<std::size_t>(b)] = a;
    }
  }
  std::unordered_map<int, int> label_of_root;
  face_labels.assign(static_cast<std::size_t>(mesh.num_faces()), 0);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const int root = Find(parent, mesh.faces(0, f));
    const auto [it, fresh] = label_of_root.emplace(root, static_cast<int>(label_of_root.size()));
    face_labels[static_cast<std::size_t>(f)] = it->second;
  }
  return static_cast<int>(label_of_root.size());
}

TriangleMesh LargestComponent(const TriangleMesh& mesh) {
  std::vector<int> labels;
  const int count = ConnectedComponents(mesh, labels);
  if (count <= 1) return mesh;
  std::vector<Eigen::Index> faces_per(static_cast<std::size_t>(count), 0);
  for (int l : labels) ++faces_per[static_cast<std::size_t>(l)];
  const int best = static_cast<int>(std::max_element(faces_per.begin(), faces_per.end()) - faces_per.begin());
  std::vector<int> new_index(static_cast<std::size_t>(mesh.num_vertices()), -1);
  TriangleMesh out;
  out.scalar_name = mesh.scalar_name;
  out.faces.resize(3, faces_per[static_cast<std::size_t>(best)]);
  std::vector<int> kept_vertices;
  Eigen::Index nf = 0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    if (labels[static_cast<std::size_t>(f)] != best) continue;
    for (int k = 0; k < 3; ++k) {
      int& idx = new_index[static_cast<std::size_t>(mesh.faces(k, f))];
      if (idx < 0) {
        idx = static_cast<int>(kept_vertices.size());
        kept_vertices.push_back(mesh.faces(k, f));
      }
      out.faces(k, nf) = idx;
    }
    ++nf;
  }
  out.vertices.resize(3, static_cast<Eigen::Index>(kept_vertices.size()));
  if (mesh.has_scalar()) out.vertex_scalar.resize(static_cast<Eigen::Index>(kept_vertices.size()));
  for (std::size_t i = 0; i < kept_vertices.size(); ++i) {
    out.vertices.col(static_cast<Eigen::Index>(i)) = mesh.vertices.col(kept_vertices[i]);
    if (mesh.has_scalar())
      out.vertex_scalar(static_cast<Eigen::Index>(i)) = mesh.vertex_scalar(kept_vertices[i]);
  }
  return out;
}

double WindingNumber(const TriangleMesh& mesh, const Eigen::Vector3d& point) {
  // Van Oosterom & Strackee's solid angle of each triangle seen from the point.
  double total = 0.0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.col(mesh.faces(0, f)).cast<double>() - point;
    const Eigen::Vector3d b = mesh.vertices.col(mesh.faces(1, f)).cast<double>() - point;
    const Eigen::Vector3d c = mesh.vertices.col(mesh.faces(2, f)).cast<double>() - point;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double numerator = a.dot(b.cross(c));
    const double denominator = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    total += 2.0 * std::atan2(numerator, denominator);
  }
  return total / (4.0 * M_PI);
}

}  // namespace vhgrasp::meshing
