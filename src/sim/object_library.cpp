#include "vhgrasp/sim/object_library.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <sstream>
#include <unordered_map>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/io/mesh_io.hpp"

namespace vhgrasp::sim {
namespace {

std::uint64_t EdgeKey(int a, int b) {
  const auto lo = static_cast<std::uint32_t>(std::min(a, b));
  const auto hi = static_cast<std::uint32_t>(std::max(a, b));
  return (static_cast<std::uint64_t>(hi) << 32) | lo;
}

/// Joins vertices that fall into the same cell of a merge_distance grid, or into a neighbouring cell within
/// the distance; returns the new index of every old vertex.
std::vector<int> MergeVertices(const Eigen::Matrix3Xf& v, double merge_distance_m, Eigen::Matrix3Xf& out,
                               long long& merged) {
  const double cell = std::max(merge_distance_m, 1e-12);
  struct CellHash {
    std::size_t operator()(const std::array<std::int64_t, 3>& k) const {
      std::uint64_t h = 1469598103934665603ULL;
      for (std::int64_t x : k) h = (h ^ static_cast<std::uint64_t>(x)) * 1099511628211ULL;
      return h;
    }
  };
  std::unordered_map<std::array<std::int64_t, 3>, std::vector<int>, CellHash> grid;
  std::vector<int> remap(v.cols());
  std::vector<Eigen::Vector3f> kept;
  const float d2 = static_cast<float>(merge_distance_m * merge_distance_m);
  for (Eigen::Index i = 0; i < v.cols(); ++i) {
    const std::array<std::int64_t, 3> k = {static_cast<std::int64_t>(std::floor(v(0, i) / cell)),
                                           static_cast<std::int64_t>(std::floor(v(1, i) / cell)),
                                           static_cast<std::int64_t>(std::floor(v(2, i) / cell))};
    int found = -1;
    for (int dx = -1; dx <= 1 && found < 0; ++dx) {
      for (int dy = -1; dy <= 1 && found < 0; ++dy) {
        for (int dz = -1; dz <= 1 && found < 0; ++dz) {
          const auto it = grid.find({k[0] + dx, k[1] + dy, k[2] + dz});
          if (it == grid.end()) continue;
          for (int j : it->second) {
            if ((kept[j] - v.col(i)).squaredNorm() <= d2) {
              found = j;
              break;
            }
          }
        }
      }
    }
    if (found < 0) {
      found = static_cast<int>(kept.size());
      kept.push_back(v.col(i));
      grid[k].push_back(found);
    } else {
      ++merged;
    }
    remap[i] = found;
  }
  out.resize(3, static_cast<Eigen::Index>(kept.size()));
  for (std::size_t i = 0; i < kept.size(); ++i) out.col(static_cast<Eigen::Index>(i)) = kept[i];
  return remap;
}

}  // namespace

TriangleMesh RepairMesh(const TriangleMesh& mesh, double merge_distance_m, RepairReport* report) {
  RepairReport r;
  Eigen::Matrix3Xf merged_vertices;
  const std::vector<int> remap =
      MergeVertices(mesh.vertices, merge_distance_m, merged_vertices, r.merged_vertices);

  // Faces: drop repeated vertices, zero area and duplicates (same vertex set).
  std::vector<Eigen::Vector3i> faces;
  faces.reserve(mesh.num_faces());
  std::unordered_map<std::uint64_t, std::vector<int>> seen;  // hash of the sorted triple -> faces
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3i t(remap[mesh.faces(0, f)], remap[mesh.faces(1, f)], remap[mesh.faces(2, f)]);
    const Eigen::Vector3f a = merged_vertices.col(t[0]), b = merged_vertices.col(t[1]),
                          c = merged_vertices.col(t[2]);
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || (b - a).cross(c - a).squaredNorm() == 0.0f) {
      ++r.degenerate_faces;
      continue;
    }
    std::array<int, 3> s = {t[0], t[1], t[2]};
    std::sort(s.begin(), s.end());
    const std::uint64_t h = (static_cast<std::uint64_t>(s[0]) * 73856093ULL) ^
                            (static_cast<std::uint64_t>(s[1]) * 19349663ULL) ^
                            (static_cast<std::uint64_t>(s[2]) * 83492791ULL);
    bool duplicate = false;
    for (int g : seen[h]) {
      std::array<int, 3> u = {faces[g][0], faces[g][1], faces[g][2]};
      std::sort(u.begin(), u.end());
      if (u == s) duplicate = true;
    }
    if (duplicate) {
      ++r.duplicate_faces;
      continue;
    }
    seen[h].push_back(static_cast<int>(faces.size()));
    faces.push_back(t);
  }

  // Orientation: breadth-first over edges shared by exactly two faces; a neighbour that runs the shared edge
  // the same way is flipped.
  const int F = static_cast<int>(faces.size());
  std::unordered_map<std::uint64_t, std::vector<int>> edge_faces;
  edge_faces.reserve(static_cast<std::size_t>(F) * 2);
  for (int f = 0; f < F; ++f) {
    for (int e = 0; e < 3; ++e) edge_faces[EdgeKey(faces[f][e], faces[f][(e + 1) % 3])].push_back(f);
  }
  const auto runs = [&](int f, int a, int b) {
    for (int e = 0; e < 3; ++e) {
      if (faces[f][e] == a && faces[f][(e + 1) % 3] == b) return true;
    }
    return false;
  };
  std::vector<int> component(F, -1);
  std::vector<char> flipped(F, 0);
  int components = 0;
  for (int seed = 0; seed < F; ++seed) {
    if (component[seed] >= 0) continue;
    std::vector<int> members;
    std::deque<int> queue{seed};
    component[seed] = components;
    while (!queue.empty()) {
      const int f = queue.front();
      queue.pop_front();
      members.push_back(f);
      for (int e = 0; e < 3; ++e) {
        const int a = faces[f][e], b = faces[f][(e + 1) % 3];
        const std::vector<int>& around = edge_faces[EdgeKey(a, b)];
        if (around.size() != 2) continue;
        const int g = around[0] == f ? around[1] : around[0];
        const bool agrees = runs(g, b, a);
        if (component[g] >= 0) continue;
        if (!agrees) {
          std::swap(faces[g][1], faces[g][2]);
          flipped[g] ^= 1;
        }
        component[g] = components;
        queue.push_back(g);
      }
    }
    // Outward: the component's signed volume about its own centre must be positive.
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (int f : members) {
      for (int k = 0; k < 3; ++k) centre += merged_vertices.col(faces[f][k]).cast<double>();
    }
    centre /= 3.0 * static_cast<double>(members.size());
    double volume = 0.0;
    for (int f : members) {
      const Eigen::Vector3d a = merged_vertices.col(faces[f][0]).cast<double>() - centre;
      const Eigen::Vector3d b = merged_vertices.col(faces[f][1]).cast<double>() - centre;
      const Eigen::Vector3d c = merged_vertices.col(faces[f][2]).cast<double>() - centre;
      volume += a.dot(b.cross(c));
    }
    if (volume < 0.0) {
      for (int f : members) {
        std::swap(faces[f][1], faces[f][2]);
        flipped[f] ^= 1;
      }
    }
    ++components;
  }
  r.flipped_faces = std::count(flipped.begin(), flipped.end(), 1);

  // Drop unused vertices.
  std::vector<int> used(merged_vertices.cols(), -1);
  int next = 0;
  for (Eigen::Vector3i& t : faces) {
    for (int k = 0; k < 3; ++k) {
      if (used[t[k]] < 0) used[t[k]] = next++;
      t[k] = used[t[k]];
    }
  }
  r.unused_vertices = merged_vertices.cols() - next;
  TriangleMesh out;
  out.vertices.resize(3, next);
  for (Eigen::Index i = 0; i < merged_vertices.cols(); ++i) {
    if (used[i] >= 0) out.vertices.col(used[i]) = merged_vertices.col(i);
  }
  out.faces.resize(3, F);
  for (int f = 0; f < F; ++f) out.faces.col(f) = faces[f];
  std::vector<int> labels;
  r.components = out.num_faces() > 0 ? meshing::ConnectedComponents(out, labels) : 0;
  r.orientation_conflicts = out.num_faces() > 0 ? meshing::AnalyzeEdges(out).misoriented_edges : 0;
  if (report) *report = r;
  return out;
}

void ObjectLibrary::Options::Validate() const {
  if (!(scale >= 0.0) || !std::isfinite(scale)) {
    throw InvalidArgument("ObjectLibrary::Options::scale = " + FormatValue(scale) +
                          "; must be > 0 (or 0: the stored units, checked)");
  }
  if (!(min_extent_m > 0.0) || !(max_extent_m > min_extent_m)) {
    throw InvalidArgument("ObjectLibrary::Options: need 0 < min_extent_m < max_extent_m; got " +
                          FormatValue(min_extent_m) + ", " + FormatValue(max_extent_m));
  }
  if (!(merge_distance_m >= 0.0)) {
    throw InvalidArgument("ObjectLibrary::Options::merge_distance_m = " + FormatValue(merge_distance_m) +
                          "; must be >= 0");
  }
}

ObjectLibrary::ObjectLibrary() : ObjectLibrary(Options{}) {}
ObjectLibrary::ObjectLibrary(Options options) : options_(options) { options_.Validate(); }

SimObject ObjectLibrary::Load(const std::filesystem::path& path) const {
  const TriangleMesh mesh = io::ReadMesh(path);
  try {
    return PrepareImpl(mesh, path.stem().string(), path);
  } catch (const InvalidArgument& e) {
    throw FormatError(path, "mesh", e.what());
  }
}

SimObject ObjectLibrary::Prepare(const TriangleMesh& mesh, const std::string& name) const {
  try {
    return PrepareImpl(mesh, name, {});
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(name + ": " + e.what());
  }
}

SimObject ObjectLibrary::PrepareImpl(const TriangleMesh& mesh, const std::string& name,
                                     const std::filesystem::path& source) const {
  mesh.Validate();
  if (mesh.num_faces() == 0) throw InvalidArgument("the mesh has no faces");
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    if (!mesh.vertices.col(i).allFinite()) {
      std::ostringstream m;
      m << "vertex " << i << " is not finite (" << mesh.vertices(0, i) << ", " << mesh.vertices(1, i) << ", "
        << mesh.vertices(2, i) << ")";
      throw InvalidArgument(m.str());
    }
  }
  SimObject o;
  o.name = name;
  o.source = source;
  o.scale = options_.scale > 0.0 ? options_.scale : 1.0;
  TriangleMesh scaled = mesh;
  scaled.vertex_scalar.resize(0);
  scaled.vertices *= static_cast<float>(o.scale);
  // Extent over the vertices faces use.
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (Eigen::Index f = 0; f < scaled.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      lo = lo.cwiseMin(scaled.vertices.col(scaled.faces(k, f)));
      hi = hi.cwiseMax(scaled.vertices.col(scaled.faces(k, f)));
    }
  }
  const double largest = (hi - lo).maxCoeff();
  if (options_.scale == 0.0 && (largest > options_.max_extent_m || largest < options_.min_extent_m)) {
    std::ostringstream m;
    m << "the largest side is " << largest << " (stored units); an object should be " << options_.min_extent_m
      << " to " << options_.max_extent_m << " m. ";
    if (largest > options_.max_extent_m && largest / 1000.0 >= options_.min_extent_m &&
        largest / 1000.0 <= options_.max_extent_m) {
      m << "It is probably in millimetres: pass scale 0.001 (--scale 0.001)";
    } else if (largest > options_.max_extent_m && largest / 100.0 <= options_.max_extent_m) {
      m << "It is probably in centimetres: pass scale 0.01 (--scale 0.01)";
    } else {
      m << "Pass the factor to metres explicitly (--scale)";
    }
    throw InvalidArgument(m.str());
  }
  o.mesh = RepairMesh(scaled, options_.merge_distance_m, &o.repair);
  if (o.mesh.num_faces() == 0) {
    throw InvalidArgument("no face is left after dropping " + std::to_string(o.repair.degenerate_faces) +
                          " degenerate ones");
  }
  o.edges = meshing::AnalyzeEdges(o.mesh);
  o.watertight = meshing::IsWatertight(o.mesh);
  o.extent_m = (o.mesh.vertices.rowwise().maxCoeff() - o.mesh.vertices.rowwise().minCoeff()).cast<double>();
  o.volume_m3 = meshing::SignedVolume(o.mesh);
  const double box_volume = o.extent_m.prod();
  if (o.volume_m3 > 1e-6 * box_volume) {
    o.centroid_m = meshing::VolumeCentroid(o.mesh);
  } else {
    o.centroid_m = meshing::AreaCentroid(o.mesh);
    o.notes.push_back("encloses no volume: the centroid is the area centroid");
  }
  if (o.edges.boundary_edges > 0) {
    o.notes.push_back(
        std::to_string(o.edges.boundary_edges) +
        " boundary edges (holes): fine for rendering and contacts; volume and centroid approximate");
  }
  if (o.edges.nonmanifold_edges > 0) {
    o.notes.push_back(std::to_string(o.edges.nonmanifold_edges) + " non-manifold edges");
  }
  if (o.repair.orientation_conflicts > 0) {
    o.notes.push_back(std::to_string(o.repair.orientation_conflicts) +
                      " edges whose faces cannot agree on an orientation (non-orientable part)");
  }
  return o;
}

std::vector<std::filesystem::path> MeshFilesIn(const std::filesystem::path& folder) {
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec)) throw IoError(folder, "not a folder");
  static const std::vector<std::string> kExtensions = {".obj", ".stl",  ".ply", ".off",
                                                       ".dae", ".gltf", ".glb"};
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    if (!entry.is_regular_file()) continue;
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
    if (std::find(kExtensions.begin(), kExtensions.end(), ext) != kExtensions.end())
      files.push_back(entry.path());
  }
  if (files.empty()) throw IoError(folder, "holds no mesh file (.obj .stl .ply .off .dae .gltf .glb)");
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<SimObject> ObjectLibrary::LoadDirectory(const std::filesystem::path& folder) const {
  std::vector<SimObject> objects;
  for (const auto& f : MeshFilesIn(folder)) objects.push_back(Load(f));
  return objects;
}

std::string SimObject::Report() const {
  std::ostringstream o;
  o.precision(4);
  o << name << ": " << mesh.num_vertices() << " vertices, " << mesh.num_faces() << " faces, extent "
    << extent_m.x() << " × " << extent_m.y() << " × " << extent_m.z() << " m, volume " << volume_m3 * 1e6
    << " cm³, centroid (" << centroid_m.x() << ", " << centroid_m.y() << ", " << centroid_m.z() << ") m, "
    << (watertight ? "watertight" : "not watertight") << ", scale " << scale << "; repair: merged "
    << repair.merged_vertices << " vertices, dropped " << repair.degenerate_faces << " degenerate and "
    << repair.duplicate_faces << " duplicate faces, flipped " << repair.flipped_faces << "; "
    << repair.components << " component(s)";
  for (const std::string& n : notes) o << "; " << n;
  return o.str();
}

}  // namespace vhgrasp::sim
