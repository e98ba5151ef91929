#include "vhgrasp/meshing/marching_cubes.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"

namespace vhgrasp::meshing {
namespace {

/// Cube corner c has offset (c & 1, (c >> 1) & 1, (c >> 2) & 1).
Eigen::Vector3i CornerOffset(int c) { return {c & 1, (c >> 1) & 1, (c >> 2) & 1}; }

/// The Kuhn triangulation: one tetrahedron per path 0 → 7 along the axes in each order.
constexpr std::array<std::array<int, 4>, 6> kTets = {
    {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}}};

struct Grid {
  Eigen::Vector3d origin;
  double step;
  Eigen::Vector3i n;  // vertices per axis
  std::int64_t Id(const Eigen::Vector3i& v) const {
    return v.x() + static_cast<std::int64_t>(n.x()) * (v.y() + static_cast<std::int64_t>(n.y()) * v.z());
  }
  std::int64_t CellId(const Eigen::Vector3i& c) const { return Id(c); }  // cells indexed by their low corner
  Eigen::Vector3i FromId(std::int64_t id) const {
    const std::int64_t x = id % n.x();
    const std::int64_t yz = id / n.x();
    return {static_cast<int>(x), static_cast<int>(yz % n.y()), static_cast<int>(yz / n.y())};
  }
  Eigen::Vector3d Position(const Eigen::Vector3i& v) const { return origin + step * v.cast<double>(); }
  bool IsCell(const Eigen::Vector3i& c) const {
    return (c.array() >= 0).all() && (c.array() < n.array() - 1).all();
  }
  bool OnBorder(const Eigen::Vector3i& c) const {
    return (c.array() == 0).any() || (c.array() == n.array() - 2).any();
  }
};

/// Lazily evaluated vertex values, filled in batches.
class Values {
 public:
  Values(const Grid& grid, const BatchField& field)
      : grid_(grid),
        field_(field),
        v_(static_cast<std::size_t>(grid.n.cast<std::int64_t>().prod()), kUnknown) {}

  /// Evaluates every not yet known corner of the given cells in one batch.
  void EnsureCells(const std::vector<std::int64_t>& cells) {
    std::vector<std::int64_t> need;
    for (std::int64_t cell : cells) {
      const Eigen::Vector3i c = grid_.FromId(cell);
      for (int k = 0; k < 8; ++k) {
        const std::int64_t id = grid_.Id(c + CornerOffset(k));
        if (std::isnan(v_[static_cast<std::size_t>(id)])) {
          v_[static_cast<std::size_t>(id)] = kPending;
          need.push_back(id);
        }
      }
    }
    Evaluate(need);
  }

  void EnsureAll() {
    std::vector<std::int64_t> all(v_.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<std::int64_t>(i);
    Evaluate(all);
  }

  double operator[](std::int64_t id) const { return v_[static_cast<std::size_t>(id)]; }
  long long evaluations() const { return evaluations_; }

  bool Active(std::int64_t cell) const {
    const Eigen::Vector3i c = grid_.FromId(cell);
    bool inside = false;
    bool outside = false;
    for (int k = 0; k < 8; ++k) ((*this)[grid_.Id(c + CornerOffset(k))] > 0.0 ? inside : outside) = true;
    return inside && outside;
  }

 private:
  static constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();
  static constexpr double kPending = std::numeric_limits<double>::infinity();

  void Evaluate(const std::vector<std::int64_t>& ids) {
    constexpr std::size_t kBatch = 1 << 16;
    for (std::size_t start = 0; start < ids.size(); start += kBatch) {
      const std::size_t count = std::min(kBatch, ids.size() - start);
      Eigen::Matrix3Xd points(3, static_cast<Eigen::Index>(count));
      for (std::size_t i = 0; i < count; ++i) {
        points.col(static_cast<Eigen::Index>(i)) = grid_.Position(grid_.FromId(ids[start + i]));
      }
      Eigen::VectorXd values;
      field_(points, values);
      for (std::size_t i = 0; i < count; ++i) {
        double v = values(static_cast<Eigen::Index>(i));
        if (!std::isfinite(v)) v = -1.0;  // a field that cannot answer counts as outside
        v_[static_cast<std::size_t>(ids[start + i])] = v;
      }
      evaluations_ += static_cast<long long>(count);
    }
  }

  const Grid& grid_;
  const BatchField& field_;
  std::vector<double> v_;
  long long evaluations_ = 0;
};

/// Emits the triangles of the given cells (in the given order) into mesh, one vertex per crossed tet edge.
TriangleMesh Extract(const Grid& grid, const Values& values, const std::vector<std::int64_t>& cells) {
  std::unordered_map<std::uint64_t, int> vertex_of_edge;
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> faces;
  const auto vertex = [&](std::int64_t a, std::int64_t b) {
    const auto lo = static_cast<std::uint64_t>(std::min(a, b));
    const auto hi = static_cast<std::uint64_t>(std::max(a, b));
    const std::uint64_t key = (lo << 32) | hi;  // ids < 2^31 (max_grid_vertices), so the key is unique
    const auto [it, fresh] = vertex_of_edge.emplace(key, static_cast<int>(vertices.size()));
    if (fresh) {
      const double fa = values[a];
      const double fb = values[b];
      const double t = fa / (fa - fb);  // fa and fb have opposite classes, so fa != fb
      const Eigen::Vector3d pa = grid.Position(grid.FromId(a));
      const Eigen::Vector3d pb = grid.Position(grid.FromId(b));
      vertices.push_back((pa + t * (pb - pa)).cast<float>());
    }
    return it->second;
  };
  for (std::int64_t cell : cells) {
    const Eigen::Vector3i c = grid.FromId(cell);
    std::array<std::int64_t, 8> id;
    std::array<Eigen::Vector3d, 8> corner;  // in grid units: exact
    for (int k = 0; k < 8; ++k) {
      id[static_cast<std::size_t>(k)] = grid.Id(c + CornerOffset(k));
      corner[static_cast<std::size_t>(k)] = (c + CornerOffset(k)).cast<double>();
    }
    for (const auto& tet : kTets) {
      std::array<int, 4> in{};
      std::array<int, 4> out{};
      int ni = 0;
      int no = 0;
      for (int k : tet) {
        if (values[id[static_cast<std::size_t>(k)]] > 0.0) {
          in[static_cast<std::size_t>(ni++)] = k;
        } else {
          out[static_cast<std::size_t>(no++)] = k;
        }
      }
      if (ni == 0 || no == 0) continue;
      // Edges crossed, in polygon order.
      std::vector<std::pair<int, int>> polygon;
      if (ni == 1) {
        polygon = {{in[0], out[0]}, {in[0], out[1]}, {in[0], out[2]}};
      } else if (no == 1) {
        polygon = {{in[0], out[0]}, {in[1], out[0]}, {in[2], out[0]}};
      } else {
        polygon = {{in[0], out[0]}, {in[0], out[1]}, {in[1], out[1]}, {in[1], out[0]}};
      }
      // Orientation from the polygon through the edge midpoints (exact in grid units, never degenerate): its
      // normal must point from the inside corners toward the outside ones.
      Eigen::Vector3d inside_c = Eigen::Vector3d::Zero();
      Eigen::Vector3d outside_c = Eigen::Vector3d::Zero();
      for (int k = 0; k < ni; ++k)
        inside_c += corner[static_cast<std::size_t>(in[static_cast<std::size_t>(k)])] / ni;
      for (int k = 0; k < no; ++k)
        outside_c += corner[static_cast<std::size_t>(out[static_cast<std::size_t>(k)])] / no;
      const auto mid = [&](const std::pair<int, int>& e) {
        return 0.5 * (corner[static_cast<std::size_t>(e.first)] + corner[static_cast<std::size_t>(e.second)]);
      };
      const Eigen::Vector3d normal =
          (mid(polygon[1]) - mid(polygon[0])).cross(mid(polygon[2]) - mid(polygon[0]));
      if (normal.dot(outside_c - inside_c) < 0.0) std::reverse(polygon.begin(), polygon.end());
      std::vector<int> v;
      for (const auto& e : polygon) {
        v.push_back(vertex(id[static_cast<std::size_t>(e.first)], id[static_cast<std::size_t>(e.second)]));
      }
      faces.emplace_back(v[0], v[1], v[2]);
      if (v.size() == 4) faces.emplace_back(v[0], v[2], v[3]);
    }
  }
  TriangleMesh mesh = TriangleMesh::FromLists(vertices, faces);
  return mesh;
}

}  // namespace

std::string MeshingResult::Report() const {
  std::ostringstream s;
  s << "S4: marching cubes on a " << grid_vertices.x() << " × " << grid_vertices.y() << " × "
    << grid_vertices.z() << " grid, " << evaluations << " evaluations; " << mesh.num_vertices()
    << " vertices, " << mesh.num_faces() << " faces, " << components
    << (components == 1 ? " component" : " components (largest kept)") << "; " << std::fixed
    << std::setprecision(1) << timings.TotalMs() << " ms.";
  return s.str();
}

void MarchingCubes::Options::Validate() const {
  if (!(resolution_m >= 5e-4 && resolution_m <= 0.1)) {
    throw InvalidArgument("MarchingCubes::Options::resolution_m = " + FormatValue(resolution_m) +
                          "; must be in [0.0005, 0.1] m");
  }
  if (!(margin_m >= 0.0) || !std::isfinite(margin_m)) {
    throw InvalidArgument("MarchingCubes::Options::margin_m = " + FormatValue(margin_m) + "; must be >= 0");
  }
  if (solid_above && !(solid_above->allFinite() && std::abs(solid_above->head<3>().norm() - 1.0) < 1e-6)) {
    throw InvalidArgument("MarchingCubes::Options::solid_above: expected (n, d) with a unit normal n");
  }
  if (max_grid_vertices < 8 || max_grid_vertices > (1LL << 31)) {
    throw InvalidArgument("MarchingCubes::Options::max_grid_vertices = " + std::to_string(max_grid_vertices) +
                          "; must be in [8, 2^31]");
  }
}

MarchingCubes::MarchingCubes() : MarchingCubes(Options{}) {}
MarchingCubes::MarchingCubes(Options options) : options_(std::move(options)) { options_.Validate(); }

namespace {

/// The meshing itself; reached_border tells whether the surface met the box's border (the mesh is then open).
MeshingResult Mesh(const MarchingCubes::Options& o, const BatchField& unclipped,
                   const Eigen::AlignedBox3d& box, const Eigen::Matrix3Xd& seeds, bool& reached_border) {
  // The zero level of the minimum is exact whatever the slope; 50 m⁻¹ is about a GPIS's own slope at its
  // surface, so that edges crossing the crease interpolate sensibly.
  constexpr double kPlaneSlope = 50.0;
  const BatchField field =
      !o.solid_above ? unclipped : [&](const Eigen::Matrix3Xd& points, Eigen::VectorXd& values) {
        unclipped(points, values);
        const Eigen::Vector4d& plane = *o.solid_above;
        for (Eigen::Index i = 0; i < points.cols(); ++i) {
          values(i) = std::min(values(i), kPlaneSlope * (plane.head<3>().dot(points.col(i)) + plane[3]));
        }
      };
  MeshingResult result;
  result.box = box;
  Grid grid;
  grid.step = o.resolution_m;
  grid.origin = box.min();
  grid.n = ((box.max() - box.min()) / o.resolution_m).array().ceil().cast<int>() + 1;
  grid.n = grid.n.cwiseMax(2);
  result.grid_vertices = grid.n;
  const double total = grid.n.cast<double>().prod();
  if (total > static_cast<double>(o.max_grid_vertices)) {
    throw Error("MarchingCubes: a " + std::to_string(grid.n.x()) + " × " + std::to_string(grid.n.y()) +
                " × " + std::to_string(grid.n.z()) + " grid exceeds max_grid_vertices = " +
                std::to_string(o.max_grid_vertices) + "; use a coarser resolution_m");
  }
  Values values(grid, field);
  std::vector<std::int64_t> active;
  {
    ScopedTimer timer(result.timings, "sample");
    if (!o.track_surface) {  // the oracle: every vertex
      values.EnsureAll();
      for (int z = 0; z + 1 < grid.n.z(); ++z)
        for (int y = 0; y + 1 < grid.n.y(); ++y)
          for (int x = 0; x + 1 < grid.n.x(); ++x) {
            const std::int64_t cell = grid.CellId({x, y, z});
            if (values.Active(cell)) active.push_back(cell);
          }
    } else {
      std::vector<char> visited(static_cast<std::size_t>(total), 0);
      std::vector<std::int64_t> wave;
      for (Eigen::Index s = 0; s < seeds.cols(); ++s) {
        const Eigen::Vector3i c = ((seeds.col(s) - grid.origin) / grid.step).array().floor().cast<int>();
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const Eigen::Vector3i q = c + Eigen::Vector3i(dx, dy, dz);
              if (!grid.IsCell(q)) continue;
              const std::int64_t id = grid.CellId(q);
              if (!visited[static_cast<std::size_t>(id)]) {
                visited[static_cast<std::size_t>(id)] = 1;
                wave.push_back(id);
              }
            }
      }
      while (!wave.empty()) {
        std::sort(wave.begin(), wave.end());
        values.EnsureCells(wave);
        std::vector<std::int64_t> next;
        for (std::int64_t cell : wave) {
          if (!values.Active(cell)) continue;
          active.push_back(cell);
          const Eigen::Vector3i c = grid.FromId(cell);
          for (int axis = 0; axis < 3; ++axis) {
            for (int step : {-1, 1}) {
              Eigen::Vector3i q = c;
              q[axis] += step;
              if (!grid.IsCell(q)) continue;
              const std::int64_t id = grid.CellId(q);
              if (!visited[static_cast<std::size_t>(id)]) {
                visited[static_cast<std::size_t>(id)] = 1;
                next.push_back(id);
              }
            }
          }
        }
        wave = std::move(next);
      }
      std::sort(active.begin(), active.end());
    }
  }
  result.evaluations = values.evaluations();
  reached_border = std::any_of(active.begin(), active.end(),
                               [&](std::int64_t cell) { return grid.OnBorder(grid.FromId(cell)); });
  if (reached_border) return result;
  {
    ScopedTimer timer(result.timings, "extract");
    const TriangleMesh all = Extract(grid, values, active);
    std::vector<int> labels;
    result.components = all.num_faces() == 0 ? 0 : ConnectedComponents(all, labels);
    result.mesh = o.keep_largest_component ? LargestComponent(all) : all;
  }
  return result;
}

Error BorderError(const Eigen::AlignedBox3d& box) {
  return Error("MarchingCubes: the surface reaches the border of the sampled box [" +
               FormatValue(box.min().x()) + ", " + FormatValue(box.max().x()) + "] × [" +
               FormatValue(box.min().y()) + ", " + FormatValue(box.max().y()) + "] × [" +
               FormatValue(box.min().z()) + ", " + FormatValue(box.max().z()) +
               "] m, so the mesh cannot close; enlarge the box (margin_m)");
}

}  // namespace

MeshingResult MarchingCubes::Run(const BatchField& field, const Eigen::AlignedBox3d& box,
                                 const Eigen::Matrix3Xd& seeds) const {
  bool reached_border = false;
  MeshingResult result = Mesh(options_, field, box, seeds, reached_border);
  if (reached_border) throw BorderError(box);
  return result;
}

MeshingResult MarchingCubes::Run(const gpis::Model& model, const ThreadPool* pool) const {
  const Options& o = options_;
  // Surface observations (value 0) seed the tracking and bound the object.
  std::vector<Eigen::Vector3d> surface;
  for (Eigen::Index i = 0; i < model.value_sites().cols(); ++i) {
    if (model.value_targets()(i) == 0.0) surface.push_back(model.value_sites().col(i));
  }
  Eigen::Matrix3Xd seeds(3, static_cast<Eigen::Index>(surface.size()));
  double radius = 0.0;
  for (std::size_t i = 0; i < surface.size(); ++i) {
    seeds.col(static_cast<Eigen::Index>(i)) = surface[i];
    radius = std::max(radius, (surface[i] - model.centre()).norm());
  }
  const BatchField field = [&](const Eigen::Matrix3Xd& points, Eigen::VectorXd& values) {
    model.PredictBatch(points, &values, nullptr, nullptr, pool);
  };
  double margin = o.margin_m > 0.0 ? o.margin_m : 0.5 * radius + 2.0 * o.resolution_m;
  for (int attempt = 0;; ++attempt) {
    const double half = std::min(radius + margin, model.served_radius_m());
    const Eigen::AlignedBox3d box(model.centre() - Eigen::Vector3d::Constant(half),
                                  model.centre() + Eigen::Vector3d::Constant(half));
    bool reached_border = false;
    MeshingResult result = Mesh(o, field, box, seeds, reached_border);
    if (reached_border) {
      if (attempt == 3 || half >= model.served_radius_m()) throw BorderError(box);
      margin *= 1.5;
      continue;
    }
    if (!o.vertex_variance) return result;
    ScopedTimer timer(result.timings, "variance");
    Eigen::VectorXd variance;
    model.PredictBatch(result.mesh.vertices.cast<double>(), nullptr, nullptr, &variance, pool);
    result.mesh.vertex_scalar = variance.cast<float>();
    result.mesh.scalar_name = "variance";
    timer.Stop();  // before result is returned, or the entry would miss it
    return result;
  }
}

}  // namespace vhgrasp::meshing
