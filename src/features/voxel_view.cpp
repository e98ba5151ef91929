#include "vhgrasp/features/voxel_view.hpp"

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/parallel.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::features {
namespace {

/// A regular grid over a box: node (i, j, k) at origin + spacing·(i, j, k).
struct Grid {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  double spacing = 0.01;
  Eigen::Vector3i n = Eigen::Vector3i::Zero();
  long Index(int i, int j, int k) const { return (static_cast<long>(k) * n.y() + j) * n.x() + i; }
  long Nodes() const { return static_cast<long>(n.x()) * n.y() * n.z(); }
  Eigen::Vector3d Node(long index) const {
    const long i = index % n.x();
    const long j = (index / n.x()) % n.y();
    const long k = index / (static_cast<long>(n.x()) * n.y());
    return origin +
           spacing * Eigen::Vector3d(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
  }
  /// The cell holding p and p's coordinates inside it; false when p lies outside the grid.
  /// (LocateRow below makes the same decisions for a row of points.)
  bool Locate(const Eigen::Vector3d& p, Eigen::Vector3i& cell, Eigen::Vector3d& t) const {
    const Eigen::Vector3d u = (p - origin) / spacing;
    for (int a = 0; a < 3; ++a) {
      if (!(u(a) >= 0.0) || u(a) > n(a) - 1) return false;
      cell(a) = std::min(static_cast<int>(u(a)), n(a) - 2);
      t(a) = u(a) - cell(a);
    }
    return true;
  }
  /// Index offsets of a cell's 8 corners from its lowest node.
  std::array<long, 8> CornerOffsets() const {
    const long sy = n.x(), sz = static_cast<long>(n.x()) * n.y();
    return {0, 1, sy, sy + 1, sz, sz + 1, sz + sy, sz + sy + 1};
  }
};

Grid MakeGrid(const Eigen::AlignedBox3d& box, double spacing) {
  Grid g;
  g.spacing = spacing;
  g.origin = box.min();
  Eigen::Vector3d per_axis;
  for (int a = 0; a < 3; ++a) per_axis(a) = std::max(2.0, std::ceil(box.sizes()(a) / spacing) + 1.0);
  const double nodes = per_axis.prod();
  if (!(nodes < 2147483648.0)) {  // node indices are 32-bit (LocateRow)
    throw InvalidArgument("VoxelView: a cache grid of " + FormatValue(nodes) + " nodes (box " +
                          FormatValue(box.sizes().x()) + " × " + FormatValue(box.sizes().y()) + " × " +
                          FormatValue(box.sizes().z()) + " m at " + FormatValue(spacing) +
                          " m); at most 2^31: use coarser resolutions or fewer, closer points");
  }
  g.n = per_axis.cast<int>();
  return g;
}

/// Where the points p_w = start + w·step, w = 0 … kRow − 1, fall on grid g: for each, the index of its cell's
/// lowest node, its coordinates inside the cell, and whether it lies inside the grid at all — exactly as
/// Grid::Locate decides, but as plain loops over the row that the compiler vectorizes (per point, Locate and
/// Index cost about 50 instructions, a third of a voxel).
constexpr int kRow = VoxelView::kCells;
struct RowCells {
  alignas(32) std::array<int, kRow> base;  ///< grids have < 2^31 nodes (checked where they are made)
  alignas(32) std::array<double, kRow> tx, ty, tz;
  alignas(32) std::array<int, kRow> inside;
};

// Separate simple loops of one type each, so that GCC vectorizes every one; with AVX2 (a clone picked at run
// time) four points at a time and the index products in 32-bit lanes.
__attribute__((target_clones("avx2", "default"))) void LocateRow(const Grid& g, const Eigen::Vector3d& start,
                                                                 const Eigen::Vector3d& step, RowCells& r) {
  const Eigen::Vector3d u0 = (start - g.origin) / g.spacing;
  const Eigen::Vector3d du = step / g.spacing;
  const double n[3] = {g.n.x() - 1.0, g.n.y() - 1.0, g.n.z() - 1.0};
  const double last_cell[3] = {g.n.x() - 2.0, g.n.y() - 2.0, g.n.z() - 2.0};
  std::array<double, kRow>* t[3] = {&r.tx, &r.ty, &r.tz};
  alignas(32) std::array<int, kRow> cell[3];
  r.inside.fill(1);
  for (int a = 0; a < 3; ++a) {
    std::array<double, kRow>& ta = *t[a];
    std::array<int, kRow>& ca = cell[a];
    const double origin = u0(a), delta = du(a), top = n[a], last = last_cell[a];
    for (int w = 0; w < kRow; ++w) {
      const double u = origin + w * delta;
      r.inside[static_cast<std::size_t>(w)] &= (u >= 0.0) & (u <= top);
      // Clamped first, so the conversion is defined for points outside (whose values are not used).
      const int i = static_cast<int>(std::min(std::max(0.0, u), last));  // NaN: 0
      ca[static_cast<std::size_t>(w)] = i;
      ta[static_cast<std::size_t>(w)] = u - i;
    }
  }
  const int sy = g.n.x(), sz = g.n.x() * g.n.y();
  for (int w = 0; w < kRow; ++w) {
    const auto k = static_cast<std::size_t>(w);
    r.base[k] = cell[2][k] * sz + cell[1][k] * sy + cell[0][k];
  }
}

/// A nearest-point grid over the points' box grown by radius: every point marks the nodes within radius of
/// it where it is the nearest so far (points in index order, ties to the lower index, so the grid depends on
/// nothing else); −1 where no point is within radius.
template <class Band>
Band MakeBandImpl(const Eigen::Matrix3Xd& observed, double spacing, double radius) {
  Eigen::AlignedBox3d box(observed.rowwise().minCoeff(), observed.rowwise().maxCoeff());
  box.min().array() -= radius;
  box.max().array() += radius;
  Band band;
  band.grid = MakeGrid(box, spacing);
  const Grid& g = band.grid;
  band.nearest.assign(static_cast<std::size_t>(g.Nodes()), -1);
  std::vector<double> best(band.nearest.size(), std::numeric_limits<double>::infinity());
  const int reach = static_cast<int>(std::ceil(radius / spacing));
  const double r2 = radius * radius;
  for (Eigen::Index q = 0; q < observed.cols(); ++q) {
    const Eigen::Vector3d u = (observed.col(q) - g.origin) / spacing;
    const Eigen::Vector3i c(static_cast<int>(std::lround(u.x())), static_cast<int>(std::lround(u.y())),
                            static_cast<int>(std::lround(u.z())));
    for (int k = std::max(0, c.z() - reach); k <= std::min(g.n.z() - 1, c.z() + reach); ++k) {
      for (int j = std::max(0, c.y() - reach); j <= std::min(g.n.y() - 1, c.y() + reach); ++j) {
        const double dz = g.origin.z() + spacing * k - observed(2, q);
        const double dy = g.origin.y() + spacing * j - observed(1, q);
        const double dyz = dy * dy + dz * dz;
        if (dyz > r2) continue;
        long n = g.Index(std::max(0, c.x() - reach), j, k);
        for (int i = std::max(0, c.x() - reach); i <= std::min(g.n.x() - 1, c.x() + reach); ++i, ++n) {
          const double dx = g.origin.x() + spacing * i - observed(0, q);
          const double d2 = dx * dx + dyz;
          if (d2 <= r2 && d2 < best[static_cast<std::size_t>(n)]) {
            best[static_cast<std::size_t>(n)] = d2;
            band.nearest[static_cast<std::size_t>(n)] = static_cast<int>(q);
          }
        }
      }
    }
  }
  return band;
}

}  // namespace

void VoxelView::Options::Validate() const {
  const auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw InvalidArgument(std::string("VoxelView::Options::") + name + " = " + FormatValue(v) +
                            "; must be > 0");
    }
  };
  positive(side_m, "side_m");
  positive(distance_clamp_m, "distance_clamp_m");
  positive(field_resolution_m, "field_resolution_m");
  positive(distance_resolution_m, "distance_resolution_m");
  positive(band_resolution_m, "band_resolution_m");
  positive(band_radius_m, "band_radius_m");
  positive(outer_band_resolution_m, "outer_band_resolution_m");
  positive(outer_band_radius_m, "outer_band_radius_m");
  if (!(cache_margin_m >= 0.0)) {
    throw InvalidArgument("VoxelView::Options::cache_margin_m = " + FormatValue(cache_margin_m) +
                          "; must be >= 0");
  }
}

struct VoxelView::Impl {
  Eigen::Matrix3Xd observed;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  Grid field_grid;
  std::vector<float> field;  ///< clamped GPIS mean at the field grid's nodes
  Grid nearest_grid;
  std::vector<int> nearest;  ///< index of the nearest observed point at each node
  /// The same on finer grids near the points (finest first); −1 at nodes beyond the band's radius.
  struct Band {
    Grid grid;
    std::vector<int> nearest;
    std::vector<char> complete;  ///< per cell (by its lowest node): all 8 corners have a nearest point
  };
  std::array<Band, 2> bands;
  /// Per coarse nearest-grid cell (by its lowest node): which level answers every voxel inside it — 0 or 1
  /// when every cell of that band overlapping it is complete and every finer band's is not, 2 (the coarse
  /// grid) when no band cell overlapping it is complete, −1 when that differs within the cell. Most voxels
  /// are far from the points, and this spares them two band look-ups that would find nothing.
  std::vector<signed char> level;
  /// Per coarse cell at level 2: the distinct nearest points of its 8 corners (usually 1–3, where the 8
  /// corners would cost 8 look-ups and 8 distances): the points of cell n are observed columns
  /// far_points[far_begin[n] .. far_begin[n + 1]). Indices, not coordinates: the list stays small enough
  /// for the cache (the observed points themselves are a few kB).
  std::vector<int> far_begin;
  std::vector<int> far_points;

  double NearestDistance(const Eigen::Vector3d& p) const {
    pcl::PointXYZ q(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
    std::vector<int> index(1);
    std::vector<float> d2(1);
    tree.nearestKSearch(q, 1, index, d2);
    return (observed.col(index[0]) - p).norm();
  }
};

VoxelView::VoxelView(const gpis::Model& model, const Eigen::Matrix3Xd& observed,
                     const Eigen::Vector3d& centre, Options options, const ThreadPool* pool)
    : model_(model), centre_(centre), options_(options) {
  options_.Validate();
  if (observed.cols() == 0) throw InvalidArgument("VoxelView: no observed surface point");
  if (!observed.allFinite() || !centre.allFinite())
    throw InvalidArgument("VoxelView: non-finite observed point or centre");
  auto impl = std::make_unique<Impl>();
  impl->observed = observed;
  impl->cloud->resize(static_cast<std::size_t>(observed.cols()));
  for (Eigen::Index i = 0; i < observed.cols(); ++i) {
    (*impl->cloud)[static_cast<std::size_t>(i)] =
        pcl::PointXYZ(static_cast<float>(observed(0, i)), static_cast<float>(observed(1, i)),
                      static_cast<float>(observed(2, i)));
  }
  impl->tree.setInputCloud(impl->cloud);
  if (options_.fast) {
    const double margin = options_.cache_margin_m > 0.0 ? options_.cache_margin_m
                                                        : 0.5 * std::sqrt(3.0) * options_.side_m + 0.05;
    Eigen::AlignedBox3d box(observed.rowwise().minCoeff(), observed.rowwise().maxCoeff());
    box.min().array() -= margin;
    box.max().array() += margin;
    impl->field_grid = MakeGrid(box, options_.field_resolution_m);
    Eigen::Matrix3Xd nodes(3, impl->field_grid.Nodes());
    for (long i = 0; i < impl->field_grid.Nodes(); ++i) nodes.col(i) = impl->field_grid.Node(i);
    Eigen::VectorXd mean;
    model.PredictBatch(nodes, &mean, nullptr, nullptr, pool);
    impl->field.resize(static_cast<std::size_t>(mean.size()));
    for (Eigen::Index i = 0; i < mean.size(); ++i)
      impl->field[static_cast<std::size_t>(i)] = static_cast<float>(std::clamp(mean(i), -1.0, 1.0));
    impl->nearest_grid = MakeGrid(box, options_.distance_resolution_m);
    impl->nearest.resize(static_cast<std::size_t>(impl->nearest_grid.Nodes()));
    const Impl& im = *impl;
    detail::ParallelFor(pool, im.nearest_grid.Nodes(), [&](int, long long i) {
      const Eigen::Vector3d p = im.nearest_grid.Node(i);
      pcl::PointXYZ q(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
      std::vector<int> index(1);
      std::vector<float> d2(1);
      im.tree.nearestKSearch(q, 1, index, d2);
      impl->nearest[static_cast<std::size_t>(i)] = index[0];
    });
  }
  if (options_.fast) {
    const std::array<std::pair<double, double>, 2> levels = {
        std::pair{options_.band_resolution_m, options_.band_radius_m},
        std::pair{options_.outer_band_resolution_m, options_.outer_band_radius_m}};
    for (std::size_t b = 0; b < levels.size(); ++b) {
      Impl::Band& band = impl->bands[b];
      band = MakeBandImpl<Impl::Band>(observed, levels[b].first, levels[b].second);
      const Grid& g = band.grid;
      band.complete.assign(band.nearest.size(), 0);
      const std::array<long, 8> corners = g.CornerOffsets();
      for (int k = 0; k + 1 < g.n.z(); ++k) {
        for (int j = 0; j + 1 < g.n.y(); ++j) {
          for (int i = 0; i + 1 < g.n.x(); ++i) {
            const long n = g.Index(i, j, k);
            bool all = true;
            for (long o : corners) all = all && band.nearest[static_cast<std::size_t>(n + o)] >= 0;
            band.complete[static_cast<std::size_t>(n)] = all;
          }
        }
      }
    }
    // The level map. A voxel in coarse cell C lies in a band cell overlapping C (Grid::Locate puts a point on
    // a shared face in the lower cell; the overlap test below counts both).
    Grid& ng = impl->nearest_grid;
    impl->level.assign(static_cast<std::size_t>(ng.Nodes()), -1);
    // For band b and a box: 1 if every overlapping band cell is complete, 0 if none is, -1 if mixed.
    const auto coverage = [&](const Impl::Band& band, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
      const Grid& g = band.grid;
      Eigen::Vector3i c0, c1;
      bool inside = true;
      for (int a = 0; a < 3; ++a) {
        const double u0 = (lo(a) - g.origin(a)) / g.spacing;
        const double u1 = (hi(a) - g.origin(a)) / g.spacing;
        if (u0 < 0.0 || u1 > g.n(a) - 1) inside = false;
        c0(a) = std::clamp(static_cast<int>(std::floor(u0)), 0, g.n(a) - 2);
        c1(a) = std::clamp(static_cast<int>(std::floor(u1)), 0, g.n(a) - 2);
        if (u1 < 0.0 || u0 > g.n(a) - 1) return 0;  // no overlap: nothing complete
      }
      bool any = false, all = inside;
      for (int k = c0.z(); k <= c1.z(); ++k) {
        for (int j = c0.y(); j <= c1.y(); ++j) {
          for (int i = c0.x(); i <= c1.x(); ++i) {
            const bool complete = band.complete[static_cast<std::size_t>(g.Index(i, j, k))];
            any = any || complete;
            all = all && complete;
          }
        }
        if (any && !all) return -1;
      }
      return all ? 1 : (any ? -1 : 0);
    };
    for (int k = 0; k + 1 < ng.n.z(); ++k) {
      for (int j = 0; j + 1 < ng.n.y(); ++j) {
        for (int i = 0; i + 1 < ng.n.x(); ++i) {
          const long n = ng.Index(i, j, k);
          const Eigen::Vector3d lo = ng.Node(n);
          const Eigen::Vector3d hi = lo + Eigen::Vector3d::Constant(ng.spacing);
          const int fine = coverage(impl->bands[0], lo, hi);
          signed char l = -1;
          if (fine == 1) {
            l = 0;
          } else if (fine == 0) {
            const int outer = coverage(impl->bands[1], lo, hi);
            l = outer == 1 ? 1 : (outer == 0 ? 2 : -1);
          }
          impl->level[static_cast<std::size_t>(n)] = l;
        }
      }
    }
    impl->far_begin.assign(static_cast<std::size_t>(ng.Nodes()) + 1, 0);
    const std::array<long, 8> corners = ng.CornerOffsets();
    for (long n = 0; n < ng.Nodes(); ++n) {
      impl->far_begin[static_cast<std::size_t>(n)] = static_cast<int>(impl->far_points.size());
      if (impl->level[static_cast<std::size_t>(n)] != 2) continue;
      std::array<int, 8> seen{};
      int distinct = 0;
      for (long o : corners) {
        const int q = impl->nearest[static_cast<std::size_t>(n + o)];
        if (std::find(seen.begin(), seen.begin() + distinct, q) != seen.begin() + distinct) continue;
        seen[static_cast<std::size_t>(distinct++)] = q;
        impl->far_points.push_back(q);
      }
    }
    impl->far_begin.back() = static_cast<int>(impl->far_points.size());
  }
  impl_ = std::move(impl);
}

VoxelView::~VoxelView() = default;

Eigen::Vector3d VoxelView::VoxelCentre(const Eigen::Isometry3d& g, int d, int h, int w) const {
  const double s = options_.side_m / kCells;
  const double half = 0.5 * (kCells - 1);
  return g.translation() + (w - half) * s * g.linear().col(0) + (h - half) * s * g.linear().col(1) +
         (d - half) * s * g.linear().col(2);
}

std::array<float, VoxelView::kPoseFeatures> VoxelView::PoseFeatures(const Eigen::Isometry3d& g) const {
  std::array<float, kPoseFeatures> f{};
  const Eigen::Vector3d t = g.translation() - centre_;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) f[static_cast<std::size_t>(4 * r + c)] = static_cast<float>(g.linear()(r, c));
    f[static_cast<std::size_t>(4 * r + 3)] = static_cast<float>(t(r));
  }
  return f;
}

void VoxelView::Compute(const std::vector<Eigen::Isometry3d>& grasps, float* voxels, float* pose,
                        const ThreadPool* pool) const {
  const Impl& im = *impl_;
  const double clamp = options_.distance_clamp_m;
  constexpr int kPerChannel = kCells * kCells * kCells;
  for (std::size_t g = 0; g < grasps.size(); ++g) {
    const auto f = PoseFeatures(grasps[g]);
    std::copy(f.begin(), f.end(), pose + g * kPoseFeatures);
  }
  if (!options_.fast) {
    for (std::size_t g = 0; g < grasps.size(); ++g) {
      Eigen::Matrix3Xd points(3, kPerChannel);
      for (int d = 0, i = 0; d < kCells; ++d) {
        for (int h = 0; h < kCells; ++h) {
          for (int w = 0; w < kCells; ++w) points.col(i++) = VoxelCentre(grasps[g], d, h, w);
        }
      }
      Eigen::VectorXd mean;
      model_.PredictBatch(points, &mean, nullptr, nullptr, pool);
      float* out = voxels + g * kFloatsPerView;
      detail::ParallelFor(pool, kPerChannel, [&](int, long long i) {
        out[i] = static_cast<float>(std::clamp(mean(i), -1.0, 1.0));
        out[kPerChannel + i] = static_cast<float>(std::min(im.NearestDistance(points.col(i)), clamp) / clamp);
      });
    }
    return;
  }
  // One task per (grasp, depth slice): fine enough to spread one grasp over the threads.
  const double s = options_.side_m / kCells;
  const double half = 0.5 * (kCells - 1);
  detail::ParallelFor(pool, static_cast<long long>(grasps.size()) * kCells, [&](int, long long task) {
    const std::size_t g = static_cast<std::size_t>(task / kCells);
    const int d = static_cast<int>(task % kCells);
    float* out = voxels + g * kFloatsPerView;
    const Eigen::Matrix3d& R = grasps[g].linear();
    const Eigen::Vector3d step_w = s * R.col(0), step_h = s * R.col(1);
    // The voxel centres of the slice, walked incrementally (VoxelCentre is the reference).
    const Eigen::Vector3d slice =
        grasps[g].translation() - half * step_w - half * step_h + (d - half) * s * R.col(2);
    Eigen::Vector3i cell = Eigen::Vector3i::Zero();
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    const Grid& fg = im.field_grid;
    const Grid& ng = im.nearest_grid;
    const long fsy = fg.n.x(), fsz = static_cast<long>(fg.n.x()) * fg.n.y();
    RowCells field_cells, near_cells;
    // The nearest observed points of a cell's 8 corners (base: its lowest node) are the candidates; the
    // exact distance to them. True when all 8 corners have one.
    const auto nearest_of_corners = [&](const Grid& grid, const std::vector<int>& nearest, long base,
                                        const Eigen::Vector3d& p, double& best) {
      bool all = true;
      for (long o : grid.CornerOffsets()) {
        const int n = nearest[static_cast<std::size_t>(base + o)];
        if (n < 0) {
          all = false;
          continue;
        }
        best = std::min(best, (im.observed.col(n) - p).squaredNorm());
      }
      return all;
    };
    for (int h = 0; h < kCells; ++h) {
      const Eigen::Vector3d row = slice + h * step_h;
      LocateRow(fg, row, step_w, field_cells);
      LocateRow(ng, row, step_w, near_cells);
      float* out0 = out + (static_cast<long>(d) * kCells + h) * kCells;
      float* out1 = out0 + kPerChannel;
      for (int w = 0; w < kCells; ++w) {
        const auto k = static_cast<std::size_t>(w);
        if (!field_cells.inside[k]) {
          out0[w] = static_cast<float>(std::clamp(model_.Mean(row + w * step_w), -1.0, 1.0));
          continue;
        }
        const float* f = im.field.data() + field_cells.base[k];
        const double tx = field_cells.tx[k], ty = field_cells.ty[k], tz = field_cells.tz[k];
        const double x0 = f[0] + tx * (f[1] - f[0]);
        const double x1 = f[fsy] + tx * (f[fsy + 1] - f[fsy]);
        const double x2 = f[fsz] + tx * (f[fsz + 1] - f[fsz]);
        const double x3 = f[fsz + fsy] + tx * (f[fsz + fsy + 1] - f[fsz + fsy]);
        const double y0 = x0 + ty * (x1 - x0);
        const double y1 = x2 + ty * (x3 - x2);
        out0[w] = static_cast<float>(y0 + tz * (y1 - y0));
      }
      for (int w = 0; w < kCells; ++w) {
        const auto k = static_cast<std::size_t>(w);
        const Eigen::Vector3d p = row + w * step_w;
        // Near the points the nearest one changes within a coarse cell, so there the bands' finer corners
        // give the candidates: the finest band whose 8 corners all have a point within its radius;
        // elsewhere the coarse grid's. The level map says which, except in cells where it varies.
        double best = std::numeric_limits<double>::infinity();
        double distance;
        if (!near_cells.inside[k]) {
          distance = im.NearestDistance(p);
        } else {
          const long coarse = near_cells.base[k];
          const signed char level = im.level[static_cast<std::size_t>(coarse)];
          if (level == 2) {
            const auto n = static_cast<std::size_t>(coarse);
            for (int q = im.far_begin[n]; q < im.far_begin[n + 1]; ++q)
              best = std::min(
                  best, (im.observed.col(im.far_points[static_cast<std::size_t>(q)]) - p).squaredNorm());
          } else if (level >= 0 && im.bands[static_cast<std::size_t>(level)].grid.Locate(p, cell, t)) {
            // (The level map only names a band whose grid covers the whole cell: Locate succeeds.)
            const Impl::Band& band = im.bands[static_cast<std::size_t>(level)];
            nearest_of_corners(band.grid, band.nearest, band.grid.Index(cell.x(), cell.y(), cell.z()), p,
                               best);
          } else {
            bool found = false;
            for (const Impl::Band& band : im.bands) {
              if (!found && band.grid.Locate(p, cell, t)) {
                found = nearest_of_corners(band.grid, band.nearest,
                                           band.grid.Index(cell.x(), cell.y(), cell.z()), p, best);
              }
            }
            if (!found) nearest_of_corners(ng, im.nearest, coarse, p, best);
          }
          distance = std::sqrt(best);
        }
        out1[w] = static_cast<float>(std::min(distance, clamp) / clamp);
      }
    }
  });
}

}  // namespace vhgrasp::features
