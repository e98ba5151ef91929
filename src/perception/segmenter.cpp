#include "vhgrasp/perception/segmenter.hpp"

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/common/common.h>
#include <pcl/filters/extract_indices.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <pcl/surface/mls.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <numbers>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>
#include <unordered_set>

#include "lccp.hpp"
#include "vhgrasp/core/convex_hull_2d.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/sampling.hpp"
#include "vhgrasp/perception/normals.hpp"

namespace vhgrasp::perception {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
/// Free-space points farther than this from every observed object point read this distance [m].
constexpr double kFreeSpaceDistanceCap = 0.05;
/// Points RANSAC scores its hypotheses on (see the planes step).
constexpr std::size_t kPlaneSamplePoints = 10000;

/// 0, 1, ..., n − 1.
std::vector<int> Iota(Eigen::Index n) {
  std::vector<int> v(static_cast<std::size_t>(n));
  std::iota(v.begin(), v.end(), 0);
  return v;
}

/// The first of the given points in every cubic voxel of side leaf: thins a cloud to a bounded density while
/// keeping real points (and their attributes), deterministically.
std::vector<int> OnePerVoxel(const Eigen::Matrix3Xf& points, const std::vector<int>& indices, double leaf) {
  // 64-bit voxel keys: with 32-bit ones a leaf of 1e-13 m overflowed the cast and merged distinct voxels (7
  // points kept of 2913); Options::Validate keeps the leaf ≥ 1 µm, so keys stay far inside 64 bits.
  using Key = Eigen::Matrix<long long, 3, 1>;
  struct KeyHash {
    std::size_t operator()(const Key& k) const {
      return (static_cast<std::size_t>(k.x()) * 73856093U) ^ (static_cast<std::size_t>(k.y()) * 19349663U) ^
             (static_cast<std::size_t>(k.z()) * 83492791U);
    }
  };
  std::unordered_set<Key, KeyHash> seen;
  seen.reserve(indices.size());
  std::vector<int> kept;
  for (int i : indices) {
    const Key key = (points.col(i).cast<double>() / leaf).array().floor().cast<long long>();
    if (seen.insert(key).second) kept.push_back(i);
  }
  return kept;
}

Cloud::Ptr ToPcl(const Eigen::Matrix3Xf& points, const std::vector<int>& indices) {
  auto cloud = std::make_shared<Cloud>();
  cloud->resize(indices.size());
  for (std::size_t i = 0; i < indices.size(); ++i) (*cloud)[i].getVector3fMap() = points.col(indices[i]);
  return cloud;
}

double SignedDistance(const Eigen::Vector4d& plane, const Eigen::Vector3f& p) {
  return plane.head<3>().dot(p.cast<double>()) + plane[3];
}

/// Voxel-grid downsampling; PCL refuses leaves so small that voxel indices overflow 32 bits, so the leaf is
/// enlarged until they fit and the caller is told.
Cloud::Ptr Downsample(const Cloud::Ptr& cloud, double leaf, double& used_leaf) {
  Eigen::Vector4f lo;
  Eigen::Vector4f hi;
  pcl::getMinMax3D(*cloud, lo, hi);
  used_leaf = leaf;
  const auto cells = [&](double l) {
    const Eigen::Array3d n = ((hi - lo).head<3>().cast<double>().array() / l).floor() + 1.0;
    return n.prod();
  };
  while (cells(used_leaf) > static_cast<double>(std::numeric_limits<std::int32_t>::max())) used_leaf *= 1.5;
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(cloud);
  const auto l = static_cast<float>(used_leaf);
  grid.setLeafSize(l, l, l);
  auto out = std::make_shared<Cloud>();
  grid.filter(*out);
  return out;
}

/// The footprint of the largest connected patch of a plane's inliers, in plane coordinates (p·u, p·v):
/// RANSAC's inliers include every surface that crosses the plane (the foot of a wall, a shelf at table
/// height), which would stretch the table's footprint. Inliers are binned into square cells of side cell_m in
/// the plane and 8-connected cells flood-filled.
std::vector<Eigen::Vector2d> LargestPatchHull(const Cloud& cloud, const pcl::Indices& inliers,
                                              const Eigen::Vector3d& u, const Eigen::Vector3d& v,
                                              double cell_m) {
  std::vector<std::pair<std::int64_t, std::int64_t>> cell_of(inliers.size());
  std::map<std::pair<std::int64_t, std::int64_t>, int> label;  // ordered: deterministic traversal
  for (std::size_t i = 0; i < inliers.size(); ++i) {
    const Eigen::Vector3d p = cloud[inliers[i]].getVector3fMap().cast<double>();
    cell_of[i] = {static_cast<std::int64_t>(std::floor(p.dot(u) / cell_m)),
                  static_cast<std::int64_t>(std::floor(p.dot(v) / cell_m))};
    label.emplace(cell_of[i], -1);
  }
  std::vector<std::size_t> component_points;
  int components = 0;
  std::vector<std::pair<std::int64_t, std::int64_t>> stack;
  for (auto& [cell, id] : label) {
    if (id >= 0) continue;
    id = components++;
    stack.push_back(cell);
    while (!stack.empty()) {
      const auto c = stack.back();
      stack.pop_back();
      for (std::int64_t di = -1; di <= 1; ++di) {
        for (std::int64_t dj = -1; dj <= 1; ++dj) {
          auto it = label.find({c.first + di, c.second + dj});
          if (it != label.end() && it->second < 0) {
            it->second = id;
            stack.push_back(it->first);
          }
        }
      }
    }
  }
  component_points.assign(static_cast<std::size_t>(components), 0);
  for (const auto& c : cell_of) ++component_points[static_cast<std::size_t>(label[c])];
  const auto largest = static_cast<int>(std::max_element(component_points.begin(), component_points.end()) -
                                        component_points.begin());
  // The footprint is the convex hull of the patch's cells (their corners), so the table hidden under and
  // behind the objects counts as table.
  std::vector<Eigen::Vector2d> corners;
  for (const auto& [cell, id] : label) {
    if (id != largest) continue;
    for (int du = 0; du <= 1; ++du) {
      for (int dv = 0; dv <= 1; ++dv) {
        corners.emplace_back(static_cast<double>(cell.first + du) * cell_m,
                             static_cast<double>(cell.second + dv) * cell_m);
      }
    }
  }
  return ConvexHull2D(std::move(corners));
}

}  // namespace

std::string_view ToString(ClusterChoice choice) {
  switch (choice) {
    case ClusterChoice::kLargest:
      return "largest";
    case ClusterChoice::kNearest:
      return "nearest";
  }
  return "unknown";
}

std::string_view ToString(Segmentation segmentation) {
  switch (segmentation) {
    case Segmentation::kEuclidean:
      return "euclidean";
    case Segmentation::kLccp:
      return "lccp";
  }
  return "unknown";
}

Segmentation ParseSegmentation(std::string_view text) {
  if (text == "euclidean") return Segmentation::kEuclidean;
  if (text == "lccp") return Segmentation::kLccp;
  throw InvalidArgument("segmentation '" + std::string(text) + "': expected 'euclidean' or 'lccp'");
}

ClusterChoice ParseClusterChoice(std::string_view text) {
  if (text == "largest") return ClusterChoice::kLargest;
  if (text == "nearest") return ClusterChoice::kNearest;
  throw InvalidArgument("cluster choice '" + std::string(text) + "': expected 'largest' or 'nearest'");
}

void Segmenter::Options::Validate() const {
  const auto positive = [](const char* name, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw InvalidArgument(std::string("Segmenter::Options::") + name + " = " + FormatValue(v) +
                            "; must be > 0");
    }
  };
  positive("max_range_m", max_range_m);
  positive("voxel_leaf_m", voxel_leaf_m);
  positive("plane_distance_m", plane_distance_m);
  positive("plane_max_iterations", plane_max_iterations);
  positive("max_planes", max_planes);
  positive("max_tilt_deg", max_tilt_deg);
  positive("max_height_m", max_height_m);
  positive("cluster_tolerance_m", cluster_tolerance_m);
  positive("min_cluster_points", min_cluster_points);
  positive("outlier_neighbors", outlier_neighbors);
  if (outlier_neighbors > 1000)
    throw InvalidArgument("Segmenter::Options::outlier_neighbors = " + std::to_string(outlier_neighbors) +
                          "; must be in [1, 1000]");
  positive("outlier_stddev", outlier_stddev);
  positive("reduced_points", reduced_points);
  if (!(object_leaf_m == 0.0 || (object_leaf_m >= 1e-6 && std::isfinite(object_leaf_m)))) {
    throw InvalidArgument("Segmenter::Options::object_leaf_m = " + FormatValue(object_leaf_m) +
                          "; must be 0 (keeps every point) or at least 1e-6 m");
  }
  if (!(min_plane_fraction > 0.0 && min_plane_fraction <= 1.0)) {
    throw InvalidArgument("Segmenter::Options::min_plane_fraction = " + FormatValue(min_plane_fraction) +
                          "; must be in (0, 1]");
  }
  if (!(support_fraction > 0.0 && support_fraction <= 1.0)) {
    throw InvalidArgument("Segmenter::Options::support_fraction = " + FormatValue(support_fraction) +
                          "; must be in (0, 1]");
  }
  positive("lccp_seed_resolution_m", lccp_seed_resolution_m);
  if (free_space_points < 0 || free_space_points > gpis::Gpis::kMaxFreeSpacePoints) {
    throw InvalidArgument("Segmenter::Options::free_space_points = " + std::to_string(free_space_points) +
                          "; must be in [0, " + std::to_string(gpis::Gpis::kMaxFreeSpacePoints) + "]");
  }
  if (free_space_foot_points < 0 ||
      free_space_foot_points > gpis::Gpis::kMaxFreeSpacePoints - free_space_points) {
    throw InvalidArgument(
        "Segmenter::Options::free_space_foot_points = " + std::to_string(free_space_foot_points) +
        " with free_space_points = " + std::to_string(free_space_points) + "; must be ≥ 0 with a sum ≤ " +
        std::to_string(gpis::Gpis::kMaxFreeSpacePoints));
  }
  positive("free_space_min_distance_m", free_space_min_distance_m);
  if (!(occlusion_max_gap_m > 0.0 && occlusion_max_gap_m <= 2.0)) {
    throw InvalidArgument("Segmenter::Options::occlusion_max_gap_m = " + FormatValue(occlusion_max_gap_m) +
                          "; must be in (0, 2]");
  }
  if (!(occlusion_rest_height_m >= 0.0 && occlusion_rest_height_m <= 0.5)) {
    throw InvalidArgument("Segmenter::Options::occlusion_rest_height_m = " +
                          FormatValue(occlusion_rest_height_m) + "; must be in [0, 0.5]");
  }
  if (!(hanging_rest_height_m >= 0.0 && hanging_rest_height_m <= 0.5)) {
    throw InvalidArgument("Segmenter::Options::hanging_rest_height_m = " +
                          FormatValue(hanging_rest_height_m) + "; must be in [0, 0.5]");
  }
  if (!(hanging_support_fraction >= 0.0 && hanging_support_fraction <= 1.0)) {
    throw InvalidArgument("Segmenter::Options::hanging_support_fraction = " +
                          FormatValue(hanging_support_fraction) + "; must be in [0, 1]");
  }
  if (!(overhang_height_m >= 0.0 && overhang_height_m <= 0.5)) {
    throw InvalidArgument("Segmenter::Options::overhang_height_m = " + FormatValue(overhang_height_m) +
                          "; must be in [0, 0.5]");
  }
  if (overhang_min_points < 1) {
    throw InvalidArgument("Segmenter::Options::overhang_min_points = " + std::to_string(overhang_min_points) +
                          "; must be at least 1");
  }
  if (!(overhang_max_gap_m > 0.0 && overhang_max_gap_m <= 0.5)) {
    throw InvalidArgument("Segmenter::Options::overhang_max_gap_m = " + FormatValue(overhang_max_gap_m) +
                          "; must be in (0, 0.5]");
  }
  if (!(lccp_concavity_tolerance_deg >= 0.0 && lccp_concavity_tolerance_deg < 90.0)) {
    throw InvalidArgument("Segmenter::Options::lccp_concavity_tolerance_deg = " +
                          FormatValue(lccp_concavity_tolerance_deg) + "; must be in [0, 90)");
  }
  if (!(parallel_tolerance_deg >= 0.0)) {
    throw InvalidArgument("Segmenter::Options::parallel_tolerance_deg = " +
                          FormatValue(parallel_tolerance_deg) + "; must be >= 0");
  }
  if (!(smoothing_radius_m >= 0.0)) {
    throw InvalidArgument("Segmenter::Options::smoothing_radius_m = " + FormatValue(smoothing_radius_m) +
                          "; must be >= 0 (0 disables smoothing)");
  }
  symmetry_options.Validate();
  if (normal_neighbors < 3) {
    throw InvalidArgument("Segmenter::Options::normal_neighbors = " + std::to_string(normal_neighbors) +
                          "; must be >= 3");
  }
  if (max_height_m <= plane_distance_m) {
    throw InvalidArgument("Segmenter::Options::max_height_m = " + FormatValue(max_height_m) +
                          "; must be > plane_distance_m (" + FormatValue(plane_distance_m) + ")");
  }
  if (up_C && !up_C->allFinite()) {
    throw InvalidArgument("Segmenter::Options::up_C = (" + FormatValue(up_C->x()) + ", " +
                          FormatValue(up_C->y()) + ", " + FormatValue(up_C->z()) + "); must be finite");
  }
  if (up_C && !(up_C->norm() > 1e-9))
    throw InvalidArgument("Segmenter::Options::up_C is zero; must be a direction");
  if (crop_box_C && crop_box_C->isEmpty()) throw InvalidArgument("Segmenter::Options::crop_box_C is empty");
}

Segmenter::Segmenter() : Segmenter(Options{}) {}

Segmenter::Segmenter(Options options) : options_(std::move(options)) { options_.Validate(); }

namespace {

/// What the steps of Segmenter::Run hand to each other.
struct Work {
  const PointCloud& scene_C;
  const Segmenter::Options& o;
  Eigen::Vector3f sensor;
  Eigen::Vector3d up;
  SegmentedScene& out;
  std::vector<int> kept;                                 ///< finite, cropped, in range: indices into scene_C
  Cloud::Ptr ds;                                         ///< the downsampled copy
  std::vector<pcl::PointIndices> plane_inliers;          ///< per plane, indices into ds
  std::vector<std::vector<Eigen::Vector2d>> footprints;  ///< per plane, in its (u, v) coordinates
  std::vector<pcl::PointIndices> above;                  ///< per plane, ds points above it over its footprint
  std::vector<pcl::PointIndices> clusters;               ///< ds indices, largest first
  PointCloud object_C;
};

/// An orthonormal basis (u, v) of the plane with normal n.
std::pair<Eigen::Vector3d, Eigen::Vector3d> PlaneBasis(const Eigen::Vector3d& n) {
  const Eigen::Vector3d u = n.unitOrthogonal();
  return {u, n.cross(u)};
}

/// 1. Finite points, crop box, range.
void FilterPoints(Work& w) {
  ScopedTimer timer(w.out.timings, "filter");
  const auto& o = w.o;
  w.kept.reserve(static_cast<std::size_t>(w.scene_C.size()));
  const float max_range2 = static_cast<float>(o.max_range_m * o.max_range_m);
  std::size_t finite = 0;
  for (Eigen::Index i = 0; i < w.scene_C.size(); ++i) {
    const Eigen::Vector3f p = w.scene_C.points.col(i);
    if (!p.allFinite()) continue;
    ++finite;
    if (o.crop_box_C && !o.crop_box_C->contains(p.cast<double>())) continue;
    if ((p - w.sensor).squaredNorm() > max_range2) continue;
    w.kept.push_back(static_cast<int>(i));
  }
  w.out.counts.emplace_back("input", static_cast<std::size_t>(w.scene_C.size()));
  w.out.counts.emplace_back("finite", finite);
  w.out.counts.emplace_back("cropped", w.kept.size());
  if (w.kept.empty()) {
    throw NotFoundError("S1", "no point left after dropping non-finite points and cropping (" +
                                  std::to_string(w.scene_C.size()) + " points in, range limit " +
                                  FormatFixed(o.max_range_m, 2) + " m" +
                                  (o.crop_box_C ? ", crop box set" : "") + ")");
  }
}

/// 2. The downsampled copy for planes and clusters.
void DownsampleScene(Work& w) {
  ScopedTimer timer(w.out.timings, "downsample");
  double leaf = 0.0;
  w.ds = Downsample(ToPcl(w.scene_C.points, w.kept), w.o.voxel_leaf_m, leaf);
  if (leaf != w.o.voxel_leaf_m) {
    w.out.notes.push_back("voxel leaf enlarged to " + FormatFixed(leaf * 1000, 1) +
                          " mm: the cloud spans too much space");
  }
  w.out.counts.emplace_back("downsampled", w.ds->size());
}

/// 3. RANSAC planes, largest first.
void ExtractPlanes(Work& w) {
  ScopedTimer timer(w.out.timings, "planes");
  const auto& o = w.o;
  const Cloud::Ptr& ds = w.ds;
  pcl::SACSegmentation<pcl::PointXYZ> sac;
  sac.setOptimizeCoefficients(true);
  sac.setModelType(pcl::SACMODEL_PLANE);
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setDistanceThreshold(o.plane_distance_m);
  sac.setMaxIterations(o.plane_max_iterations);
  const auto min_inliers = static_cast<std::size_t>(
      std::max(3.0, std::ceil(o.min_plane_fraction * static_cast<double>(ds->size()))));
  // Indices of ds not yet assigned to a plane.
  auto remaining = std::make_shared<pcl::Indices>(ds->size());
  for (std::size_t i = 0; i < ds->size(); ++i) (*remaining)[i] = static_cast<pcl::index_t>(i);
  for (int k = 0; k < o.max_planes && remaining->size() >= min_inliers; ++k) {
    // RANSAC hypotheses are scored on an evenly strided subset (cost ∝ points × iterations); the inliers
    // are then taken from every remaining point.
    const std::size_t stride = (remaining->size() + kPlaneSamplePoints - 1) / kPlaneSamplePoints;
    auto subset = std::make_shared<pcl::Indices>();
    for (std::size_t i = 0; i < remaining->size(); i += stride) subset->push_back((*remaining)[i]);
    sac.setInputCloud(ds);
    sac.setIndices(subset);
    pcl::PointIndices sampled_inliers;
    pcl::ModelCoefficients coefficients;
    sac.segment(sampled_inliers, coefficients);
    if (coefficients.values.size() != 4) break;
    PlaneCandidate plane;
    plane.coefficients << coefficients.values[0], coefficients.values[1], coefficients.values[2],
        coefficients.values[3];
    plane.coefficients /= plane.coefficients.head<3>().norm();
    pcl::PointIndices inliers;
    for (auto i : *remaining) {
      if (std::abs(SignedDistance(plane.coefficients, (*ds)[i].getVector3fMap())) <= o.plane_distance_m) {
        inliers.indices.push_back(i);
      }
    }
    if (inliers.indices.size() < min_inliers) break;
    if (SignedDistance(plane.coefficients, w.sensor) < 0.0) plane.coefficients = -plane.coefficients;
    plane.inliers = inliers.indices.size();
    plane.tilt_deg = std::acos(std::clamp(plane.coefficients.head<3>().dot(w.up), -1.0, 1.0)) * kRadToDeg;
    plane.sensor_height_m = SignedDistance(plane.coefficients, w.sensor);
    w.out.planes.push_back(plane);
    std::vector<char> is_inlier(ds->size(), 0);
    for (auto i : inliers.indices) is_inlier[static_cast<std::size_t>(i)] = 1;
    auto rest = std::make_shared<pcl::Indices>();
    for (auto i : *remaining) {
      if (!is_inlier[static_cast<std::size_t>(i)]) rest->push_back(i);
    }
    remaining = rest;
    w.plane_inliers.push_back(std::move(inliers));
  }
  if (w.out.planes.empty()) {
    throw NotFoundError("S1", "RANSAC found no plane with at least " +
                                  FormatFixed(o.min_plane_fraction * 100, 1) + " % of the " +
                                  std::to_string(ds->size()) + " downsampled points (inlier distance " +
                                  FormatFixed(o.plane_distance_m * 1000, 1) + " mm)");
  }
}

/// 4. For every plane tilted little enough: its footprint and the points above it, over the footprint.
void PointsAbovePlanes(Work& w) {
  ScopedTimer timer(w.out.timings, "above_plane");
  const auto& o = w.o;
  w.above.assign(w.out.planes.size(), {});
  w.footprints.assign(w.out.planes.size(), {});
  for (std::size_t k = 0; k < w.out.planes.size(); ++k) {
    PlaneCandidate& plane = w.out.planes[k];
    if (plane.tilt_deg > o.max_tilt_deg) continue;
    const auto [u, v] = PlaneBasis(plane.coefficients.head<3>());
    w.footprints[k] = LargestPatchHull(*w.ds, w.plane_inliers[k].indices, u, v, o.cluster_tolerance_m);
    auto& idx = w.above[k].indices;
    for (std::size_t i = 0; i < w.ds->size(); ++i) {
      const Eigen::Vector3f p = (*w.ds)[i].getVector3fMap();
      const double h = SignedDistance(plane.coefficients, p);
      if (!(h > o.plane_distance_m && h <= o.max_height_m)) continue;
      const Eigen::Vector3d q = p.cast<double>();
      if (InsideConvexPolygon(w.footprints[k], Eigen::Vector2d(q.dot(u), q.dot(v)))) {
        idx.push_back(static_cast<pcl::index_t>(i));
      }
    }
    plane.points_above = idx.size();
  }
}

/// Whether plane p is the top of an object resting on plane l (Options::support_fraction); if so, why.
std::optional<std::string> RestsOn(const Work& w, std::size_t p, std::size_t l) {
  const auto& o = w.o;
  const PlaneCandidate& top = w.out.planes[p];
  const PlaneCandidate& low = w.out.planes[l];
  if (!(low.sensor_height_m > top.sensor_height_m)) return std::nullopt;  // l is not below p
  // Height of p above l and the share of p's inliers over l's footprint.
  const auto [u, v] = PlaneBasis(low.coefficients.head<3>());
  double height = 0.0;
  std::size_t over = 0;
  for (auto i : w.plane_inliers[p].indices) {
    const Eigen::Vector3f q = (*w.ds)[i].getVector3fMap();
    height += SignedDistance(low.coefficients, q);
    const Eigen::Vector3d d = q.cast<double>();
    if (InsideConvexPolygon(w.footprints[l], Eigen::Vector2d(d.dot(u), d.dot(v)))) ++over;
  }
  const auto n = static_cast<double>(w.plane_inliers[p].indices.size());
  height /= n;
  if (!(height > 0.0 && height < o.max_height_m)) return std::nullopt;
  if (2 * over < w.plane_inliers[p].indices.size()) return std::nullopt;
  const double load = static_cast<double>(top.inliers + top.points_above);
  const double share = load / std::max<double>(1.0, static_cast<double>(low.points_above));
  if (share >= o.support_fraction) return std::nullopt;
  return "plane " + std::to_string(p + 1) + " (" + std::to_string(top.inliers) +
         " inliers) is the top of an object on plane " + std::to_string(l + 1) + ": " +
         FormatFixed(height * 100, 1) + " cm above it, over its footprint, and with what stands on it " +
         FormatFixed(share * 100, 0) + " % of the points above plane " + std::to_string(l + 1) +
         " (a support carries at least support_fraction = " + FormatFixed(o.support_fraction * 100, 0) +
         " %)";
}

/// 5. The table: least tilt among planes with enough points above; among near-parallel supports, nearest.
void ChooseTable(Work& w) {
  const auto& o = w.o;
  auto& planes = w.out.planes;
  const auto eligible = [&](const PlaneCandidate& p) {
    return p.tilt_deg <= o.max_tilt_deg && p.points_above >= static_cast<std::size_t>(o.min_cluster_points);
  };
  double best_tilt = std::numeric_limits<double>::infinity();
  for (const auto& p : planes) {
    if (eligible(p)) best_tilt = std::min(best_tilt, p.tilt_deg);
  }
  std::vector<std::size_t> parallel;
  for (std::size_t k = 0; k < planes.size(); ++k) {
    if (eligible(planes[k]) && planes[k].tilt_deg <= best_tilt + o.parallel_tolerance_deg)
      parallel.push_back(k);
  }
  for (std::size_t p : parallel) {
    for (std::size_t l : parallel) {
      if (l == p || planes[p].rests_on >= 0) continue;
      if (auto why = RestsOn(w, p, l)) {
        planes[p].rests_on = static_cast<int>(l);
        w.out.notes.push_back(*why);
      }
    }
  }
  for (std::size_t k : parallel) {
    if (planes[k].rests_on >= 0) continue;
    if (w.out.chosen_plane < 0 || planes[k].sensor_height_m < planes[w.out.chosen_plane].sensor_height_m) {
      w.out.chosen_plane = static_cast<int>(k);
    }
  }
  if (w.out.chosen_plane < 0) {
    const auto level = std::min_element(planes.begin(), planes.end(),
                                        [](const auto& a, const auto& b) { return a.tilt_deg < b.tilt_deg; });
    if (level->tilt_deg <= o.max_tilt_deg) {
      throw NotFoundError(
          "S1",
          "nothing on the table: the plane most nearly level (" + std::to_string(level->inliers) +
              " inliers, tilt " + FormatFixed(level->tilt_deg, 1) + "° from up) has " +
              std::to_string(level->points_above) +
              " points above it, fewer than min_cluster_points = " + std::to_string(o.min_cluster_points));
    }
    std::string found;
    for (const auto& p : planes) {
      found += (found.empty() ? "" : "; ") + std::to_string(p.inliers) + " inliers, tilt " +
               FormatFixed(p.tilt_deg, 1) + "°, " + std::to_string(p.points_above) + " points above";
    }
    throw NotFoundError("S1", "no table: none of the " + std::to_string(planes.size()) +
                                  " planes is within max_tilt_deg = " + FormatFixed(o.max_tilt_deg, 0) +
                                  "° of up (" + found + "); is --up_C right?");
  }
  const auto& table = planes[static_cast<std::size_t>(w.out.chosen_plane)];
  w.out.plane_C = table.coefficients;
  w.out.notes.push_back("table: plane " + std::to_string(w.out.chosen_plane + 1) + " of " +
                        std::to_string(planes.size()) + " (" + std::to_string(table.inliers) +
                        " inliers, tilt " + FormatFixed(table.tilt_deg, 1) + "° from up, sensor " +
                        FormatFixed(table.sensor_height_m, 3) + " m above it)");
  w.out.counts.emplace_back("table_inliers", table.inliers);
  w.out.counts.emplace_back("above_table", table.points_above);
}

/// Directions from the sensor binned into small cones about an axis: the cells of a z-buffer (the free-space
/// step's and the occlusion merge's). A point on or behind the sensor's plane normal to the axis has none.
class ViewCones {
 public:
  using Cell = std::pair<long long, long long>;
  ViewCones(const Eigen::Vector3d& sensor, const Eigen::Vector3d& axis, double cone_rad)
      : sensor_(sensor), axis_(axis), ax_(axis.unitOrthogonal()), ay_(axis.cross(ax_)), cone_(cone_rad) {}
  std::optional<Cell> Of(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - sensor_;
    const double z = d.dot(axis_);
    if (!(z > 1e-6)) return std::nullopt;
    return Cell(static_cast<long long>(std::floor(d.dot(ax_) / z / cone_)),
                static_cast<long long>(std::floor(d.dot(ay_) / z / cone_)));
  }

 private:
  Eigen::Vector3d sensor_, axis_, ax_, ay_;
  double cone_;
};

/// A z-buffer of the downsampled points (table, clusters, the rest): per cone of directions from the sensor,
/// the nearest point's range and its cluster (label, −1: none). The cone: one voxel at the nearest point's
/// range (a near occluder's voxels are farther apart in angle than a far one's). Only the cells that queries
/// can reach are kept: those of `region` (every point a query is of, or the ends of the segments queried: a
/// segment's cells lie between its ends') and `ring` cells around them — a scene of 118 k downsampled points
/// has a few thousand there.
class ClusterZBuffer {
 public:
  ClusterZBuffer(const Cloud& ds, const std::vector<int>& label, const Eigen::Vector3d& sensor,
                 const Eigen::Vector3d& axis, double voxel_leaf_m, const std::vector<Eigen::Vector3d>& region,
                 long long ring)
      : cones_(sensor, axis, ConeOf(ds, sensor, voxel_leaf_m)) {
    ViewCones::Cell lo{std::numeric_limits<long long>::max(), std::numeric_limits<long long>::max()};
    ViewCones::Cell hi{std::numeric_limits<long long>::min(), std::numeric_limits<long long>::min()};
    for (const Eigen::Vector3d& p : region) {
      if (const auto c = cones_.Of(p)) {
        lo = {std::min(lo.first, c->first - ring), std::min(lo.second, c->second - ring)};
        hi = {std::max(hi.first, c->first + ring), std::max(hi.second, c->second + ring)};
      }
    }
    for (std::size_t i = 0; i < ds.size(); ++i) {
      const Eigen::Vector3d p = ds[i].getVector3fMap().cast<double>();
      if (!p.allFinite()) continue;
      const auto c = cones_.Of(p);
      if (!c || c->first < lo.first || c->first > hi.first || c->second < lo.second ||
          c->second > hi.second) {
        continue;
      }
      const double range = (p - sensor).norm();
      auto [it, fresh] = nearest_.emplace(*c, std::make_pair(range, label[i]));
      if (!fresh && range < it->second.first) it->second = {range, label[i]};
    }
  }
  /// The nearest return (range, label) in p's cell and the cells within `ring` of it; none where the sensor
  /// saw nothing there.
  std::optional<std::pair<double, int>> Front(const Eigen::Vector3d& p, long long ring) const {
    const auto c = cones_.Of(p);
    if (!c) return std::nullopt;
    std::optional<std::pair<double, int>> front;
    for (long long du = -ring; du <= ring; ++du) {
      for (long long dv = -ring; dv <= ring; ++dv) {
        const auto it = nearest_.find({c->first + du, c->second + dv});
        if (it != nearest_.end() && (!front || it->second.first < front->first)) front = it->second;
      }
    }
    return front;
  }

 private:
  static double ConeOf(const Cloud& ds, const Eigen::Vector3d& sensor, double voxel_leaf_m) {
    double nearest_range = std::numeric_limits<double>::infinity();
    for (const auto& q : ds.points) {
      const Eigen::Vector3d p = q.getVector3fMap().cast<double>();
      if (p.allFinite()) nearest_range = std::min(nearest_range, (p - sensor).norm());
    }
    return std::max(0.002, voxel_leaf_m / std::max(nearest_range, 0.1));
  }
  ViewCones cones_;
  std::map<ViewCones::Cell, std::pair<double, int>> nearest_;
};

/// Largest first; ties by first index, so the order never depends on the sort's stability.
void SortClusters(std::vector<pcl::PointIndices>& clusters) {
  std::sort(clusters.begin(), clusters.end(), [](const pcl::PointIndices& a, const pcl::PointIndices& b) {
    if (a.indices.size() != b.indices.size()) return a.indices.size() > b.indices.size();
    return a.indices.front() < b.indices.front();
  });
}

/// Clusters found to be parts of one object (union-find): Join two, then ApplyTo replaces the clusters by
/// their unions (indices sorted), largest first.
class ClusterUnion {
 public:
  explicit ClusterUnion(std::size_t n) : parent_(n) {
    std::iota(parent_.begin(), parent_.end(), std::size_t{0});
  }
  std::size_t Root(std::size_t c) {
    while (parent_[c] != c) c = parent_[c] = parent_[parent_[c]];
    return c;
  }
  void Join(std::size_t a, std::size_t b) { parent_[Root(b)] = Root(a); }
  void ApplyTo(std::vector<pcl::PointIndices>& clusters) {
    std::map<std::size_t, pcl::PointIndices> joined;
    for (std::size_t c = 0; c < clusters.size(); ++c) {
      auto& into = joined[Root(c)].indices;
      into.insert(into.end(), clusters[c].indices.begin(), clusters[c].indices.end());
    }
    clusters.clear();
    for (auto& [root, c] : joined) {
      std::sort(c.indices.begin(), c.indices.end());
      clusters.push_back(std::move(c));
    }
    SortClusters(clusters);
  }

 private:
  std::vector<std::size_t> parent_;
};

/// 6. Clusters of the points above the table, Euclidean or LCCP; largest first.
void ExtractClusters(Work& w) {
  ScopedTimer timer(w.out.timings, "clusters");
  const auto& o = w.o;
  const auto& above = w.above[static_cast<std::size_t>(w.out.chosen_plane)].indices;
  auto& clusters = w.clusters;
  if (o.segmentation == Segmentation::kEuclidean) {
    auto indices = std::make_shared<pcl::Indices>(above);
    auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
    tree->setInputCloud(w.ds, indices);
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> ece;
    ece.setClusterTolerance(o.cluster_tolerance_m);
    ece.setMinClusterSize(o.min_cluster_points);
    ece.setMaxClusterSize(std::numeric_limits<int>::max());
    ece.setSearchMethod(tree);
    ece.setInputCloud(w.ds);
    ece.setIndices(indices);
    ece.extract(clusters);
    for (auto& c : clusters) std::sort(c.indices.begin(), c.indices.end());
  } else {
    detail::LccpParameters p;
    p.voxel_resolution_m = o.voxel_leaf_m;
    p.seed_resolution_m = o.lccp_seed_resolution_m;
    p.concavity_tolerance_deg = o.lccp_concavity_tolerance_deg;
    for (auto& patch : detail::LccpPatches(*w.ds, std::vector<int>(above.begin(), above.end()), p)) {
      if (patch.size() < static_cast<std::size_t>(o.min_cluster_points)) continue;
      pcl::PointIndices c;
      c.indices.assign(patch.begin(), patch.end());
      clusters.push_back(std::move(c));
    }
  }
  SortClusters(clusters);
  w.out.counts.emplace_back("clusters", clusters.size());
  if (clusters.empty()) {
    throw NotFoundError(
        "S1", "no object: the " + std::to_string(above.size()) +
                  " points above the table form no cluster of at least " +
                  std::to_string(o.min_cluster_points) + " points (" +
                  (o.segmentation == Segmentation::kEuclidean
                       ? "Euclidean, tolerance " + FormatFixed(o.cluster_tolerance_m * 1000, 0) + " mm"
                       : std::string("LCCP")) +
                  ")");
  }
}

/// What the cluster-merging steps (6b–6d) measure of the current clusters: each downsampled point's cluster
/// (−1: none), every clustered point, each cluster's lowest and highest point above the table, and the mean
/// direction from the sensor to the clustered points (the z-buffers' axis).
struct Patches {
  explicit Patches(const Work& w)
      : ds(*w.ds),
        plane(w.out.planes[static_cast<std::size_t>(w.out.chosen_plane)].coefficients),
        up(plane.head<3>()),
        sensor(w.sensor.cast<double>()),
        label(ds.size(), -1),
        all(std::make_shared<pcl::Indices>()),
        bottom(w.clusters.size(), std::numeric_limits<double>::infinity()),
        top(w.clusters.size(), -std::numeric_limits<double>::infinity()) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::size_t c = 0; c < w.clusters.size(); ++c) {
      for (int i : w.clusters[c].indices) {
        label[static_cast<std::size_t>(i)] = static_cast<int>(c);
        all->push_back(i);
        const Eigen::Vector3d p = Point(i);
        sum += p - sensor;
        bottom[c] = std::min(bottom[c], Height(p));
        top[c] = std::max(top[c], Height(p));
      }
    }
    axis = sum.normalized();
  }
  Eigen::Vector3d Point(int i) const {
    return ds[static_cast<std::size_t>(i)].getVector3fMap().cast<double>();
  }
  double Height(const Eigen::Vector3d& p) const { return up.dot(p) + plane[3]; }

  const Cloud& ds;
  Eigen::Vector4d plane;
  Eigen::Vector3d up, sensor, axis;
  std::vector<int> label;
  std::shared_ptr<pcl::Indices> all;
  std::vector<double> bottom, top;
};

/// Replaces the clusters by the unions `joins` made and notes why: "N <what>(s) joined ... (<step>): why; …".
void ApplyJoins(Work& w, ClusterUnion& joins, const std::vector<std::string>& why, const std::string& what,
                const std::string& step) {
  if (why.empty()) return;
  joins.ApplyTo(w.clusters);
  std::string note = std::to_string(why.size()) + " " + what + " (" + step + "): ";
  for (std::size_t i = 0; i < why.size(); ++i) note += (i ? "; " : "") + why[i];
  w.out.notes.push_back(note);
  w.out.counts.emplace_back("clusters_after_" + step, w.clusters.size());
}

/// 6b. Parts of one object seen on either side of a nearer one (an occluder). Two clusters are one object
/// when both rest on the table, their tops are at the same height, and the gap between them (the segment
/// joining their nearest points in the middle third of their height, beyond 1.5 cm of either end) is nowhere
/// seen empty (no return behind it) and at least half of it is hidden from the sensor by a point of a third
/// cluster at least 1 cm nearer (half: a depth camera sees nothing in the shadow beside an occluder). Where
/// the camera saw the table or the floor through the gap, they stay apart. No connectivity-based clustering
/// joins such parts (mOSD's occluded scenes: docs/benchmarks.md).
void MergeOccludedParts(Work& w) {
  const auto& o = w.o;
  if (!o.merge_occluded || w.clusters.size() < 3) return;
  ScopedTimer timer(w.out.timings, "occlusion_merge");
  const Patches patches(w);
  const Cloud& ds = patches.ds;
  const Eigen::Vector3d& sensor = patches.sensor;
  const auto point = [&](int i) { return patches.Point(i); };
  const auto height = [&](const Eigen::Vector3d& p) { return patches.Height(p); };
  const std::vector<double>& bottom = patches.bottom;
  const std::vector<double>& top = patches.top;
  const std::size_t n = w.clusters.size();
  std::vector<Eigen::Vector3d> region;
  for (int i : *patches.all) region.push_back(point(i));
  const ClusterZBuffer zbuffer(ds, patches.label, sensor, patches.axis, o.voxel_leaf_m, region, 1);
  // What the sensor saw along the ray through a gap point: a third cluster in front of it (hidden), a
  // return behind it (the ray passed: seen empty), or neither (no return nearby, as in a depth camera's
  // shadow beside an occluder; a return at its depth; the parts themselves; the table in front).
  enum class Seen { kHidden, kEmpty, kUnknown };
  const auto seen = [&](const Eigen::Vector3d& p, std::size_t a, std::size_t b) {
    const auto front = zbuffer.Front(p, 1);
    if (!front) return Seen::kUnknown;
    const auto [range, by] = *front;
    if (by == static_cast<int>(a) || by == static_cast<int>(b)) return Seen::kUnknown;
    const double r = (p - sensor).norm();
    if (range > r + 0.01) return Seen::kEmpty;
    if (range < r - 0.01 && by >= 0) return Seen::kHidden;
    return Seen::kUnknown;
  };
  ClusterUnion joins(n);
  // The gap is measured in the middle third of the parts' height: near the table, table points in front of
  // a gap sample are hardly nearer than it, and near the tops the parts' outlines differ most.
  std::vector<std::shared_ptr<pcl::Indices>> middle(n);
  for (std::size_t c = 0; c < n; ++c) {
    middle[c] = std::make_shared<pcl::Indices>();
    for (int i : w.clusters[c].indices) {
      const double h = height(point(i));
      if (h >= top[c] / 3.0 && h <= 2.0 * top[c] / 3.0) middle[c]->push_back(i);
    }
  }
  constexpr double kEndM = 0.015, kStepM = 0.005;
  int merged = 0;
  for (std::size_t a = 0; a < n; ++a) {
    if (bottom[a] > o.occlusion_rest_height_m || middle[a]->empty()) continue;
    pcl::KdTreeFLANN<pcl::PointXYZ> tree;
    tree.setInputCloud(w.ds, middle[a]);
    for (std::size_t b = a + 1; b < n; ++b) {
      if (bottom[b] > o.occlusion_rest_height_m || joins.Root(a) == joins.Root(b)) continue;
      if (std::abs(top[a] - top[b]) > std::max(0.015, 0.1 * std::max(top[a], top[b]))) continue;
      // The nearest pair of points of the two.
      double best = std::numeric_limits<double>::infinity();
      Eigen::Vector3d pa = Eigen::Vector3d::Zero(), pb = Eigen::Vector3d::Zero();
      pcl::Indices k(1);
      std::vector<float> d2(1);
      for (int i : *middle[b]) {
        if (tree.nearestKSearch(ds[static_cast<std::size_t>(i)], 1, k, d2) == 1 && d2[0] < best) {
          best = d2[0];
          pa = point(k[0]);
          pb = point(i);
        }
      }
      const double gap = std::sqrt(best);
      if (!(gap >= 2.0 * kEndM + kStepM && gap <= o.occlusion_max_gap_m)) continue;
      // One object: nothing of the gap seen empty, and at least half of it hidden behind a third cluster.
      int hidden = 0, samples = 0;
      bool empty = false;
      for (double t = kEndM; t <= gap - kEndM && !empty; t += kStepM) {
        const Seen v = seen(pa + (t / gap) * (pb - pa), a, b);
        ++samples;
        hidden += v == Seen::kHidden ? 1 : 0;
        empty = v == Seen::kEmpty;
      }
      if (empty || 2 * hidden < samples) continue;
      joins.Join(a, b);
      ++merged;
    }
  }
  if (merged == 0) return;
  joins.ApplyTo(w.clusters);
  w.out.notes.push_back(std::to_string(merged) +
                        " pair(s) of clusters joined: parts of one object on either side " +
                        "of an occluder (occlusion_merge)");
  w.out.counts.emplace_back("clusters_after_occlusion_merge", w.clusters.size());
}

/// 6c. Parts of one object that LCCP split at a concave junction (a drill's grip from its barrel and its
/// battery, a bottle's handle): a separate object rests on the table or on another object. A patch whose
/// lowest point is more than hanging_rest_height_m above the table and of whose lowest centimetre less than
/// hanging_support_fraction lies on a patch just below it (within 1.5 cm across and 0.3–4 cm down) hangs from
/// the patches it touches (points within cluster_tolerance_m: never more than Euclidean clustering would
/// join) and is joined with them. A box stacked on another keeps its
/// own cluster (its bottom lies on the lower box); a part no single view shows resting is not joined.
void MergeHangingParts(Work& w) {
  const auto& o = w.o;
  if (!o.merge_hanging || o.segmentation != Segmentation::kLccp || w.clusters.size() < 2) return;
  ScopedTimer timer(w.out.timings, "hanging_merge");
  const Patches patches(w);
  const Cloud& ds = patches.ds;
  const Eigen::Vector3d& up = patches.up;
  const auto point = [&](int i) { return patches.Point(i); };
  const auto height = [&](const Eigen::Vector3d& p) { return patches.Height(p); };
  const std::vector<int>& label = patches.label;
  const std::shared_ptr<pcl::Indices>& all = patches.all;
  const std::vector<double>& bottom = patches.bottom;
  const std::size_t n = w.clusters.size();
  constexpr double kBandM = 0.01, kAcrossM = 0.015, kDownMinM = 0.003, kDownMaxM = 0.04;
  const double touch_m = o.cluster_tolerance_m;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(w.ds, all);
  std::vector<std::set<std::size_t>> touching(n);
  std::vector<int> band(n, 0);
  std::map<std::pair<std::size_t, std::size_t>, int> on;  // bottom-band points of a with b just below
  pcl::Indices k;
  std::vector<float> d2;
  const double radius = std::max(std::hypot(kAcrossM, kDownMaxM), touch_m);
  for (int i : *all) {
    const std::size_t a = static_cast<std::size_t>(label[static_cast<std::size_t>(i)]);
    if (bottom[a] <= o.hanging_rest_height_m) continue;  // rests on the table
    const Eigen::Vector3d p = point(i);
    const double h = height(p);
    const bool in_band = h <= bottom[a] + kBandM;
    band[a] += in_band ? 1 : 0;
    tree.radiusSearch(ds[static_cast<std::size_t>(i)], in_band ? radius : touch_m, k, d2);
    std::set<std::size_t> below;
    for (std::size_t j = 0; j < k.size(); ++j) {
      const std::size_t b = static_cast<std::size_t>(label[static_cast<std::size_t>(k[j])]);
      if (b == a) continue;
      if (d2[j] <= touch_m * touch_m) touching[a].insert(b);
      const Eigen::Vector3d d = point(k[j]) - p;
      const double down = -up.dot(d);
      if (in_band && down >= kDownMinM && down <= kDownMaxM && (d + up * down).norm() <= kAcrossM) {
        below.insert(b);
      }
    }
    for (const std::size_t b : below) ++on[{a, b}];
  }
  ClusterUnion joins(n);
  std::vector<std::string> why;
  for (std::size_t a = 0; a < n; ++a) {
    if (bottom[a] <= o.hanging_rest_height_m || touching[a].empty() || band[a] == 0) continue;
    double support = 0.0;
    for (const std::size_t b : touching[a]) {
      const auto it = on.find({a, b});
      if (it != on.end()) support = std::max(support, static_cast<double>(it->second) / band[a]);
    }
    if (support >= o.hanging_support_fraction) continue;  // stacked on b
    for (const std::size_t b : touching[a]) joins.Join(a, b);
    why.push_back(std::to_string(w.clusters[a].indices.size()) + " points, lowest " +
                  FormatFixed(bottom[a] * 100, 1) + " cm above the table, " + FormatFixed(support * 100, 0) +
                  " % of its bottom on a patch below, touching " + std::to_string(touching[a].size()));
  }
  ApplyJoins(w, joins, why, "hanging patch(es) joined to the patches they touch", "hanging_merge");
}

/// 6d. A part that stands out in the air and goes on behind another patch: a patch resting on the table of
/// which at least overhang_min_points points overhang seen table (overhang_height_m or more above the table,
/// the table seen right beneath them, 3 cm or more beside the patch's own footprint, its points within 1.5 cm
/// of its lowest) and come within overhang_max_gap_m of another patch b, the gap between them seen behind b
/// (at least three quarters of its samples every 5 mm; three or more) and nowhere seen empty. Nothing holds
/// such a part up but what it meets out of view: a drill standing on its barrel's back shows its grip in the
/// air beside and behind the barrel, the junction hidden by it. A box or a standing can has no point above
/// seen table; a bowl's rim and a lying tin's sides do, but beside another object their gap is seen (mOSD:
/// one join, two halves of one bowl; measured on the labelled mOSD scenes).
void MergeOverhangingParts(Work& w) {
  const auto& o = w.o;
  if (!o.merge_overhang || w.clusters.size() < 2) return;
  ScopedTimer timer(w.out.timings, "overhang_merge");
  const Patches patches(w);
  const Cloud& ds = patches.ds;
  const Eigen::Vector3d& up = patches.up;
  const Eigen::Vector3d& sensor = patches.sensor;
  const auto point = [&](int i) { return patches.Point(i); };
  const auto height = [&](const Eigen::Vector3d& p) { return patches.Height(p); };
  const std::vector<int>& label = patches.label;
  const std::vector<double>& bottom = patches.bottom;
  const std::size_t n = w.clusters.size();
  std::vector<Eigen::Vector3d> region;  // the clusters' points and the table right beneath them
  for (int i : *patches.all) {
    const Eigen::Vector3d p = point(i);
    region.push_back(p);
    region.push_back(p - height(p) * up);
  }
  const ClusterZBuffer zbuffer(ds, label, sensor, patches.axis, o.voxel_leaf_m, region, 1);
  constexpr double kFootBandM = 0.015, kClearM = 0.03, kSeenM = 0.01, kStepM = 0.005;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(w.ds, patches.all);
  const auto [eu, ev] = PlaneBasis(up);
  const auto flat = [&](const Eigen::Vector3d& p) { return Eigen::Vector2d(eu.dot(p), ev.dot(p)); };
  ClusterUnion joins(n);
  std::vector<std::string> why;
  pcl::Indices k;
  std::vector<float> d2;
  for (std::size_t a = 0; a < n; ++a) {
    if (bottom[a] > o.hanging_rest_height_m) continue;  // hangs or stands on another: not resting
    std::vector<Eigen::Vector2d> footprint;
    for (int i : w.clusters[a].indices) {
      const Eigen::Vector3d p = point(i);
      if (height(p) <= bottom[a] + kFootBandM) footprint.push_back(flat(p));
    }
    std::vector<int> overhang;
    for (int i : w.clusters[a].indices) {
      const Eigen::Vector3d p = point(i);
      const double h = height(p);
      if (h < o.overhang_height_m) continue;
      const Eigen::Vector3d foot = p - h * up;
      const Eigen::Vector2d f = flat(foot);
      if (std::any_of(footprint.begin(), footprint.end(),
                      [&](const Eigen::Vector2d& q) { return (q - f).squaredNorm() < kClearM * kClearM; })) {
        continue;
      }
      const auto front = zbuffer.Front(foot, 0);
      if (front && front->second < 0 && std::abs(front->first - (foot - sensor).norm()) <= kSeenM) {
        overhang.push_back(i);
      }
    }
    if (static_cast<int>(overhang.size()) < o.overhang_min_points) continue;
    // The patch nearest the overhanging part, and the gap to it.
    double best = std::numeric_limits<double>::infinity();
    std::size_t b = a;
    Eigen::Vector3d pa = Eigen::Vector3d::Zero(), pb = Eigen::Vector3d::Zero();
    for (int i : overhang) {
      tree.radiusSearch(ds[static_cast<std::size_t>(i)], o.overhang_max_gap_m, k, d2);
      for (std::size_t j = 0; j < k.size(); ++j) {
        const std::size_t c = static_cast<std::size_t>(label[static_cast<std::size_t>(k[j])]);
        if (c != a && d2[j] < best) {
          best = d2[j];
          b = c;
          pa = point(i);
          pb = point(k[j]);
        }
      }
    }
    if (b == a) continue;
    const double gap = std::sqrt(best);
    // The part goes on behind b: most of the gap lies behind b as the sensor saw it, none of it seen empty.
    bool empty = false;
    int behind = 0, samples = 0;
    for (double t = kStepM; t < gap - kStepM && !empty; t += kStepM) {
      const Eigen::Vector3d q = pa + (t / gap) * (pb - pa);
      const double r = (q - sensor).norm();
      const auto front = zbuffer.Front(q, 1);
      ++samples;
      behind += front && front->second == static_cast<int>(b) && front->first < r - kSeenM ? 1 : 0;
      empty = front && front->second != static_cast<int>(a) && front->second != static_cast<int>(b) &&
              front->first > r + kSeenM;
    }
    empty = empty || samples < 3 || 4 * behind < 3 * samples;
    if (empty) continue;
    joins.Join(a, b);
    why.push_back(std::to_string(w.clusters[a].indices.size()) + " points, " +
                  std::to_string(overhang.size()) + " of them in the air above seen table, " +
                  FormatFixed(gap * 100, 1) + " cm from a patch of " +
                  std::to_string(w.clusters[b].indices.size()));
  }
  ApplyJoins(w, joins, why, "overhanging patch(es) joined to the patch they go on behind", "overhang_merge");
}

/// 7. The object's cluster.
void ChooseCluster(Work& w) {
  const auto& o = w.o;
  int chosen = 0;
  if (o.cluster_index >= 0) {
    if (o.cluster_index >= static_cast<int>(w.clusters.size())) {
      throw InvalidArgument("Segmenter::Options::cluster_index = " + std::to_string(o.cluster_index) +
                            "; only " + std::to_string(w.clusters.size()) +
                            " clusters were found (0-based, largest first)");
    }
    chosen = o.cluster_index;
  } else if (o.cluster_choice == ClusterChoice::kNearest) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t c = 0; c < w.clusters.size(); ++c) {
      for (auto i : w.clusters[c].indices) {
        const double d = ((*w.ds)[i].getVector3fMap().cast<double>() - o.nearest_to_C).squaredNorm();
        if (d < best) {
          best = d;
          chosen = static_cast<int>(c);
        }
      }
    }
  }
  w.out.chosen_cluster = chosen;
}

/// The kept input points above the table that lie within a voxel diagonal of a downsampled point of the given
/// clusters (a point lies within that of its voxel's centroid), in input order, each with the cluster of its
/// nearest such point.
std::vector<std::pair<int, int>> FullResolutionMembers(const Work& w,
                                                       const std::vector<std::size_t>& cluster_ids) {
  const auto& o = w.o;
  auto cloud = std::make_shared<Cloud>();
  std::vector<int> owner;
  for (std::size_t c : cluster_ids) {
    for (auto i : w.clusters[c].indices) {
      cloud->push_back((*w.ds)[i]);
      owner.push_back(static_cast<int>(c));
    }
  }
  Eigen::Vector4f lo;
  Eigen::Vector4f hi;
  pcl::getMinMax3D(*cloud, lo, hi);
  const double leaf = o.voxel_leaf_m;
  const Eigen::Array3f margin = Eigen::Array3f::Constant(static_cast<float>(leaf));
  const Eigen::Array3f box_lo = lo.head<3>().array() - margin;
  const Eigen::Array3f box_hi = hi.head<3>().array() + margin;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  const float radius2 = static_cast<float>(3.0 * leaf * leaf);
  std::vector<std::pair<int, int>> members;
  pcl::Indices nn(1);
  std::vector<float> nn_d2(1);
  for (int i : w.kept) {
    const Eigen::Vector3f p = w.scene_C.points.col(i);
    if ((p.array() < box_lo).any() || (p.array() > box_hi).any()) continue;
    const double h = SignedDistance(w.out.plane_C, p);
    if (!(h > o.plane_distance_m && h <= o.max_height_m)) continue;
    pcl::PointXYZ q(p.x(), p.y(), p.z());
    if (tree.nearestKSearch(q, 1, nn, nn_d2) == 1 && nn_d2[0] <= radius2) {
      members.emplace_back(i, owner[static_cast<std::size_t>(nn[0])]);
    }
  }
  return members;
}

/// 8. The chosen cluster at full resolution: original points near its downsampled points, above the table,
/// thinned to one per object_leaf_m cube.
void GatherObject(Work& w) {
  ScopedTimer timer(w.out.timings, "gather");
  const auto& o = w.o;
  const auto chosen = static_cast<std::size_t>(w.out.chosen_cluster);
  std::vector<int> dense;
  for (const auto& [point, cluster] : FullResolutionMembers(w, {chosen})) dense.push_back(point);
  w.out.counts.emplace_back("object_downsampled", w.clusters[chosen].indices.size());
  w.out.counts.emplace_back("object_gathered", dense.size());
  if (o.object_leaf_m > 0.0) dense = OnePerVoxel(w.scene_C.points, dense, o.object_leaf_m);
  w.object_C = w.scene_C.Select(dense);
  w.out.counts.emplace_back("object_dense", dense.size());
}

/// 9. Statistical outlier removal.
void RemoveOutliers(Work& w) {
  ScopedTimer timer(w.out.timings, "outliers");
  auto cloud = ToPcl(w.object_C.points, Iota(w.object_C.size()));
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
  sor.setInputCloud(cloud);
  sor.setMeanK(w.o.outlier_neighbors);
  sor.setStddevMulThresh(w.o.outlier_stddev);
  pcl::Indices inliers;
  sor.filter(inliers);
  w.object_C = w.object_C.Select(std::vector<int>(inliers.begin(), inliers.end()));
  w.out.counts.emplace_back("after_outlier_removal", w.object_C.size());
}

/// 10. Moving-least-squares smoothing, then normals toward the sensor.
void SmoothAndEstimateNormals(Work& w) {
  ScopedTimer timer(w.out.timings, "normals");
  const auto& o = w.o;
  PointCloud& object_C = w.object_C;
  std::vector<int> source = Iota(object_C.size());  // cloud point k came from object_C point source[k]
  auto cloud = ToPcl(object_C.points, source);
  // Moving least squares (PCL) projects each point onto a quadric fitted to its neighbours, which removes
  // most depth noise (the paper's "denoising"). Normals are then the PCA normals of the smoothed points:
  // the quadric's own normal blends the faces over the whole radius at every edge.
  if (o.smoothing_radius_m > 0.0) {
    pcl::MovingLeastSquares<pcl::PointXYZ, pcl::PointXYZ> mls;
    mls.setInputCloud(cloud);
    mls.setSearchMethod(std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
    mls.setSearchRadius(o.smoothing_radius_m);
    mls.setPolynomialOrder(2);
    mls.setComputeNormals(false);
    auto smoothed = std::make_shared<Cloud>();
    mls.process(*smoothed);
    const auto& corresponding = mls.getCorrespondingIndices()->indices;
    source.assign(corresponding.begin(), corresponding.end());
    cloud = smoothed;
  }
  Eigen::Matrix3Xf smoothed(3, static_cast<Eigen::Index>(cloud->size()));
  for (std::size_t k = 0; k < cloud->size(); ++k)
    smoothed.col(static_cast<Eigen::Index>(k)) = (*cloud)[k].getVector3fMap();
  const Eigen::Matrix3Xf nrm = EstimateNormals(smoothed, o.normal_neighbors, w.sensor);
  std::vector<int> valid;
  Eigen::Matrix3Xf points(3, static_cast<Eigen::Index>(cloud->size()));
  Eigen::Matrix3Xf normals(3, static_cast<Eigen::Index>(cloud->size()));
  for (std::size_t k = 0; k < cloud->size(); ++k) {
    const Eigen::Vector3f p = smoothed.col(static_cast<Eigen::Index>(k));
    const Eigen::Vector3f n = nrm.col(static_cast<Eigen::Index>(k));
    if (!p.allFinite() || !n.allFinite()) continue;  // EstimateNormals already faces the sensor
    points.col(static_cast<Eigen::Index>(valid.size())) = p;
    normals.col(static_cast<Eigen::Index>(valid.size())) = n;
    valid.push_back(source[k]);
  }
  object_C = object_C.Select(valid);
  object_C.points = points.leftCols(static_cast<Eigen::Index>(valid.size()));
  object_C.normals = normals.leftCols(static_cast<Eigen::Index>(valid.size()));
  w.out.counts.emplace_back("with_normals", object_C.size());
  if (object_C.size() < 3) {
    throw NotFoundError("S1", "the chosen cluster kept only " + std::to_string(object_C.size()) +
                                  " points after outlier removal and normal estimation");
  }
}

/// 11. The scene frame W (design §2), the object in it and its bounding box.
void SceneFrame(Work& w) {
  SegmentedScene& out = w.out;
  const Eigen::Vector3d centroid = w.object_C.points.cast<double>().rowwise().mean();
  std::string note;
  out.T_CW = SceneFrameFrom(out.plane_C, centroid, w.sensor.cast<double>(), &note);
  if (!note.empty()) out.notes.push_back(note);
  out.object_W = Transformed(w.object_C, out.T_CW.inverse());
  // The lowest centimetre of a resting object lies within the table's inlier band, so when the object
  // reaches down into it the box is extended to the table.
  out.bbox_min_W = out.object_W.points.cast<double>().rowwise().minCoeff();
  out.bbox_max_W = out.object_W.points.cast<double>().rowwise().maxCoeff();
  if (out.bbox_min_W.z() <= 2.0 * w.o.plane_distance_m) out.bbox_min_W.z() = 0.0;
}

/// 12. Reduced observations for the GPIS, every cluster in W for the report, and the per-point labels.
void Summarize(Work& w) {
  SegmentedScene& out = w.out;
  {
    ScopedTimer timer(out.timings, "reduce");
    out.reduced_W = out.object_W.Select(FarthestPointSample(out.object_W.points, w.o.reduced_points));
    out.counts.emplace_back("reduced", out.reduced_W.size());
  }
  const Eigen::Isometry3d T_WC = out.T_CW.inverse();
  for (const auto& c : w.clusters) {
    Eigen::Matrix3Xd pts(3, static_cast<Eigen::Index>(c.indices.size()));
    for (std::size_t i = 0; i < c.indices.size(); ++i) {
      pts.col(static_cast<Eigen::Index>(i)) = T_WC * (*w.ds)[c.indices[i]].getVector3fMap().cast<double>();
    }
    ClusterInfo info;
    info.points = c.indices.size();
    info.centroid_W = pts.rowwise().mean();
    info.extent_W = pts.rowwise().maxCoeff() - pts.rowwise().minCoeff();
    out.clusters.push_back(info);
  }
  if (w.o.label_points) {
    ScopedTimer timer(out.timings, "label_points");
    std::vector<std::size_t> all(w.clusters.size());
    std::iota(all.begin(), all.end(), std::size_t{0});
    out.cluster_of_point.assign(static_cast<std::size_t>(w.scene_C.size()), -1);
    for (const auto& [point, cluster] : FullResolutionMembers(w, all))
      out.cluster_of_point[static_cast<std::size_t>(point)] = cluster;
  }
}

/// 13. Free space the camera saw near the object (Options::free_space_points): points along the rays from the
/// sensor to the table points around the object and to the object's own points, inside a box around the
/// object, at least free_space_min_distance_m from every object point; the table around the object (z = 0,
/// seen); points just under the object's footprint (nothing is below the table); and points just above the
/// table beside it (Options::free_space_foot_points). Each with its distance
/// to the observed surface (under the table: its depth), for the GPIS's value −min(1, s·d). Spread by
/// farthest-point sampling; deterministic.
void FreeSpace(Work& w) {
  const auto& o = w.o;
  SegmentedScene& out = w.out;
  if (o.free_space_points == 0) return;
  std::optional<ScopedTimer> timer(std::in_place, out.timings, "free_space_rays");
  const Eigen::Isometry3d T_WC = out.T_CW.inverse();
  const Eigen::Vector3d sensor_W = T_WC * w.sensor.cast<double>();
  const Eigen::Vector3d extent = out.extent_W();
  const double margin_xy = 0.03 + 0.5 * std::max(extent.x(), extent.y());
  const double margin_z = 0.03 + 0.25 * extent.z();
  const Eigen::Vector3d lo(out.bbox_min_W.x() - margin_xy, out.bbox_min_W.y() - margin_xy, 0.0);
  const Eigen::Vector3d hi(out.bbox_max_W.x() + margin_xy, out.bbox_max_W.y() + margin_xy,
                           out.bbox_max_W.z() + margin_z);
  const auto inside = [&](const Eigen::Vector3d& p) {
    return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
  };
  // Distances to where the object may be: its observed points and its shadow, the space behind them (seen
  // from the sensor) down to the table, which no ray saw and where its hidden side lies. The shadow is
  // sampled along the rays behind the object's downsampled points, every half cell: a free point's distance
  // to these bounds its distance to the object's surface from below, up to the samples' spacing.
  auto object = std::make_shared<Cloud>();
  object->resize(static_cast<std::size_t>(out.object_W.size()));
  for (Eigen::Index i = 0; i < out.object_W.size(); ++i)
    (*object)[static_cast<std::size_t>(i)].getVector3fMap() = out.object_W.points.col(i);
  const double step = std::max(0.01, extent.maxCoeff() / 25.0);
  pcl::KdTreeFLANN<pcl::PointXYZ> observed_tree;
  observed_tree.setInputCloud(object);
  pcl::KdTreeFLANN<pcl::PointXYZ> shadow_tree;  // the observed points and the shadow
  if (o.free_space_shadow) {
    auto shadow = std::make_shared<Cloud>(*object);
    const double half = 0.5 * step;
    const auto add = [&](const Eigen::Vector3d& q) {
      pcl::PointXYZ point;
      point.getVector3fMap() = q.cast<float>();
      shadow->push_back(point);
    };
    for (auto i : w.clusters[static_cast<std::size_t>(out.chosen_cluster)].indices) {
      const Eigen::Vector3d p_W = T_WC * (*w.ds)[i].getVector3fMap().cast<double>();
      const Eigen::Vector3d away = (p_W - sensor_W).normalized();
      for (double t = half;; t += half) {
        const Eigen::Vector3d q = p_W + t * away;
        if (q.z() < 0.0 || !inside(q)) break;
        add(q);
      }
      // The object's foot: the table's inliers took the points within the plane distance of it, so below
      // the lowest seen points the object reaches down to the table.
      if (p_W.z() < o.plane_distance_m + step) {
        for (double z = p_W.z() - half; z > 0.0; z -= half) add(Eigen::Vector3d(p_W.x(), p_W.y(), z));
        add(Eigen::Vector3d(p_W.x(), p_W.y(), 0.0));
      }
    }
    shadow_tree.setInputCloud(shadow);
  }
  pcl::Indices nn(1);
  std::vector<float> nn_d2(1);
  // Distance to the nearest point of a set, capped (a bounded radius search: an exact nearest-neighbour
  // search from far away visits most of the tree and cost 0.2 s per scene).
  const auto distance = [&](const pcl::KdTreeFLANN<pcl::PointXYZ>& tree, const Eigen::Vector3d& p,
                            double cap) {
    const pcl::PointXYZ q(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
    return tree.radiusSearch(q, cap, nn, nn_d2, 1) >= 1 ? std::sqrt(static_cast<double>(nn_d2[0])) : cap;
  };
  Eigen::Matrix3Xf candidates(3, 0);
  std::vector<double> depth_below;  // > 0: an under-table point, its depth
  std::vector<Eigen::Vector3f> found;
  const auto consider = [&](const Eigen::Vector3d& p, double below) {
    found.push_back(p.cast<float>());
    depth_below.push_back(below);
  };
  // Rays: from each endpoint toward the sensor, in steps of one cell, while inside the box (distances come
  // later, for the thinned candidates only). The cell is 1 cm, coarser for a large object so that the work
  // stays bounded (a 35 cm cluster of clutter took 2 s at 1 cm).
  std::unordered_set<long long> walked;  // endpoints: one per cell of the table / object
  const auto first_in_cell = [&](const Eigen::Vector3d& p) {
    const auto key = [&](double v) { return static_cast<long long>(std::floor(v / step)) & 0x1FFFFF; };
    return walked.insert((key(p.x()) << 42) | (key(p.y()) << 21) | key(p.z())).second;
  };
  const auto walk = [&](const Eigen::Vector3d& end, bool include_end) {
    const Eigen::Vector3d to_sensor = sensor_W - end;
    const double length = to_sensor.norm();
    if (!(length > step)) return;
    const Eigen::Vector3d dir = to_sensor / length;
    for (double t = include_end ? 0.0 : step; t < length; t += step) {
      const Eigen::Vector3d q = end + t * dir;
      if (!inside(q)) break;  // the endpoints lie inside the box, which is convex
      consider(q, 0.0);
    }
  };
  const auto& table = w.plane_inliers[static_cast<std::size_t>(out.chosen_plane)].indices;
  for (auto i : table) {
    const Eigen::Vector3d p_W = T_WC * (*w.ds)[i].getVector3fMap().cast<double>();
    if (p_W.x() < lo.x() || p_W.x() > hi.x() || p_W.y() < lo.y() || p_W.y() > hi.y()) continue;
    const Eigen::Vector3d on_table(p_W.x(), p_W.y(), 0.0);
    if (first_in_cell(on_table)) walk(on_table, true);  // the seen table itself, then the ray above it
  }
  for (auto i : w.clusters[static_cast<std::size_t>(out.chosen_cluster)].indices) {
    const Eigen::Vector3d p_W = T_WC * (*w.ds)[i].getVector3fMap().cast<double>();
    if (first_in_cell(p_W)) walk(p_W, false);
  }
  // Under the footprint: 2 cm below the table, one point per 2 cm cell of the table under which an object
  // point was seen (the hidden half's footprint is not known, so nothing is claimed there).
  const double depth = 0.02;
  std::set<std::pair<long long, long long>> cells;  // ordered: deterministic
  for (Eigen::Index i = 0; i < out.object_W.size(); ++i) {
    const Eigen::Vector3f p = out.object_W.points.col(i);
    cells.insert({static_cast<long long>(std::floor(p.x() / depth)),
                  static_cast<long long>(std::floor(p.y() / depth))});
  }
  for (const auto& [cx, cy] : cells) {
    consider(Eigen::Vector3d((static_cast<double>(cx) + 0.5) * depth, (static_cast<double>(cy) + 0.5) * depth,
                             -depth),
             depth);
  }
  if (found.empty()) {
    out.notes.push_back("free space: no sample (no seen table or ray near the object)");
    return;
  }
  candidates.resize(3, static_cast<Eigen::Index>(found.size()));
  for (std::size_t i = 0; i < found.size(); ++i) candidates.col(static_cast<Eigen::Index>(i)) = found[i];
  timer.emplace(out.timings, "free_space_select");
  // A z-buffer of the object as the sensor saw it: per small cone of directions, the nearest object point's
  // range. A candidate behind it is not known to be free (a ray through it hit the object first; so does any
  // ray of a spurious depth return behind the object).
  // The cone: 6 mrad, ~4 mm at 0.7 m, about two object points across.
  const ViewCones cones(sensor_W,
                        (out.object_W.points.cast<double>().rowwise().mean() - sensor_W).normalized(), 0.006);
  std::map<ViewCones::Cell, double> nearest_range;
  for (Eigen::Index i = 0; i < out.object_W.size(); ++i) {
    const Eigen::Vector3d p = out.object_W.points.col(i).cast<double>();
    if (const auto c = cones.Of(p)) {
      const double range = (p - sensor_W).norm();
      auto [it, fresh] = nearest_range.emplace(*c, range);
      if (!fresh) it->second = std::min(it->second, range);
    }
  }
  const auto occluded = [&](const Eigen::Vector3d& p) {
    const auto c = cones.Of(p);
    if (!c) return false;
    const auto it = nearest_range.find(*c);
    return it != nearest_range.end() && it->second < (p - sensor_W).norm() - 0.005;
  };
  // One per cell (the ray steps and the table points crowd near the sensor side), seen free and far enough
  // from the observed surface, then spread.
  std::vector<int> thinned = OnePerVoxel(candidates, Iota(candidates.cols()), step);
  // The distance queries cost: at most 8× the points wanted go on, an even stride of the cells.
  const std::size_t query_cap = 8 * static_cast<std::size_t>(o.free_space_points);
  if (thinned.size() > query_cap) {
    std::vector<int> strided;
    const double stride = static_cast<double>(thinned.size()) / static_cast<double>(query_cap);
    for (std::size_t k = 0; k < query_cap; ++k)
      strided.push_back(thinned[static_cast<std::size_t>(static_cast<double>(k) * stride)]);
    thinned = std::move(strided);
  }
  // A candidate above the table is used when seen free and far enough from the observed points; what the
  // GPIS is told of the surface's distance is to the observed points or the shadow.
  const auto claim = [&](const Eigen::Vector3d& p) -> std::optional<double> {
    if (occluded(p)) return std::nullopt;
    const double d = distance(observed_tree, p, kFreeSpaceDistanceCap);
    if (d < o.free_space_min_distance_m) return std::nullopt;
    return o.free_space_shadow ? distance(shadow_tree, p, d) : d;
  };
  // The used candidates (columns `source` of points, with their distances), spread: at most `wanted` go out.
  const auto spread = [&](const Eigen::Matrix3Xf& points, const std::vector<int>& source,
                          const std::vector<double>& distances, int wanted) {
    Eigen::Matrix3Xf pool(3, static_cast<Eigen::Index>(source.size()));
    for (std::size_t i = 0; i < source.size(); ++i)
      pool.col(static_cast<Eigen::Index>(i)) = points.col(source[i]);
    for (int k : FarthestPointSample(pool, wanted))
      out.free_space_W.push_back({pool.col(k).cast<double>(), distances[static_cast<std::size_t>(k)]});
  };
  std::vector<int> source;
  std::vector<double> distances;
  for (int i : thinned) {
    const double below = depth_below[static_cast<std::size_t>(i)];
    const std::optional<double> d = below > 0.0 ? below : claim(candidates.col(i).cast<double>());
    if (!d) continue;
    source.push_back(i);
    distances.push_back(*d);
  }
  spread(candidates, source, distances, o.free_space_points);
  // The object's foot (Options::free_space_foot_points): the 1 cm cells and the thinning above leave the
  // lowest centimetre beside the object nearly unconstrained, where a one-view estimate's hidden side flares
  // (the table band gives the GPIS no object points there). Every seen table point within 2 cm, horizontally,
  // of an observed object point was reached by a ray that passed just above the table: points 3, 6 and 9 mm
  // up along it, one per 5 mm cube, seen free and far enough from the observed points.
  if (o.free_space_foot_points > 0) {
    const std::size_t before = out.free_space_W.size();
    auto footprint = std::make_shared<Cloud>(*object);
    for (auto& q : *footprint) q.z = 0.0F;
    pcl::KdTreeFLANN<pcl::PointXYZ> footprint_tree;
    footprint_tree.setInputCloud(footprint);
    std::vector<Eigen::Vector3f> raised;
    for (auto i : table) {
      const Eigen::Vector3d p_W = T_WC * (*w.ds)[i].getVector3fMap().cast<double>();
      if (p_W.x() < lo.x() || p_W.x() > hi.x() || p_W.y() < lo.y() || p_W.y() > hi.y()) continue;
      const Eigen::Vector3d on_table(p_W.x(), p_W.y(), 0.0);
      if (!(distance(footprint_tree, on_table, 0.03) < 0.02)) continue;
      const Eigen::Vector3d dir = (sensor_W - on_table).normalized();
      if (!(dir.z() > 0.0)) continue;
      for (double h : {0.003, 0.006, 0.009}) raised.push_back((on_table + (h / dir.z()) * dir).cast<float>());
    }
    Eigen::Matrix3Xf foot(3, static_cast<Eigen::Index>(raised.size()));
    for (std::size_t i = 0; i < raised.size(); ++i) foot.col(static_cast<Eigen::Index>(i)) = raised[i];
    std::vector<int> kept;
    std::vector<double> foot_distances;
    for (int i : OnePerVoxel(foot, Iota(foot.cols()), 0.005)) {
      if (const std::optional<double> d = claim(foot.col(i).cast<double>())) {
        kept.push_back(i);
        foot_distances.push_back(*d);
      }
    }
    spread(foot, kept, foot_distances, o.free_space_foot_points);
    out.counts.emplace_back("free_space_foot", out.free_space_W.size() - before);
  }
  out.counts.emplace_back("free_space", out.free_space_W.size());
}

/// 14. The symmetry completion (Options::symmetry): the z-buffer is every kept point of the scene at full
/// resolution, in W.
void Symmetry(Work& w) {
  const auto& o = w.o;
  SegmentedScene& out = w.out;
  if (!o.symmetry) return;
  ScopedTimer timer(out.timings, "symmetry");
  const Eigen::Isometry3f T_WC = out.T_CW.inverse().cast<float>();
  Eigen::Matrix3Xf scene_W(3, static_cast<Eigen::Index>(w.kept.size()));
  for (std::size_t i = 0; i < w.kept.size(); ++i)
    scene_W.col(static_cast<Eigen::Index>(i)) = T_WC * w.scene_C.points.col(w.kept[i]);
  SymmetryCompletion c = CompleteBySymmetry(out.object_W, out.reduced_W, scene_W,
                                            (T_WC * w.sensor).cast<double>(), o.symmetry_options);
  out.completion_W = std::move(c.points_W);
  out.symmetry_planes = std::move(c.planes);
  out.notes.push_back(std::move(c.note));
  out.counts.emplace_back("completion", static_cast<std::size_t>(out.completion_W.size()));
}

}  // namespace

Eigen::Isometry3d SceneFrameFrom(const Eigen::Vector4d& plane_C, const Eigen::Vector3d& centroid_C,
                                 const Eigen::Vector3d& sensor_C, std::string* note) {
  if (note) note->clear();
  const Eigen::Vector3d n = plane_C.head<3>();
  // The distance in single precision, as S1 has always computed it from its float points.
  const Eigen::Vector3d origin = centroid_C - SignedDistance(plane_C, centroid_C.cast<float>()) * n;
  const auto project = [&](const Eigen::Vector3d& v) { return Eigen::Vector3d(v - v.dot(n) * n); };
  Eigen::Vector3d x = project(centroid_C - sensor_C);
  if (x.norm() < 0.01) {
    x = project(Eigen::Vector3d::UnitX());
    if (note) *note = "sensor straight above the object: W's x is C's x projected onto the table";
  }
  if (x.norm() < 1e-6) x = project(Eigen::Vector3d::UnitY());  // C's x is the table normal itself
  x.normalize();
  Eigen::Isometry3d T_CW = Eigen::Isometry3d::Identity();
  T_CW.linear().col(0) = x;
  T_CW.linear().col(1) = n.cross(x);
  T_CW.linear().col(2) = n;
  T_CW.translation() = origin;
  return T_CW;
}

SegmentedScene Segmenter::Run(const PointCloud& scene_C) const {
  scene_C.Validate();
  if (scene_C.empty()) throw InvalidArgument("Segmenter::Run: the scene cloud is empty");
  SegmentedScene out;
  out.sensor_origin_C = scene_C.sensor_origin;
  out.sensor_orientation_C = scene_C.sensor_orientation;
  Work w{scene_C,
         options_,
         scene_C.sensor_origin,
         (options_.up_C ? *options_.up_C : Eigen::Vector3d(0, -1, 0)).normalized(),
         out,
         {},
         {},
         {},
         {},
         {},
         {},
         {}};
  FilterPoints(w);
  DownsampleScene(w);
  ExtractPlanes(w);
  PointsAbovePlanes(w);
  ChooseTable(w);
  ExtractClusters(w);
  MergeOccludedParts(w);
  MergeHangingParts(w);
  MergeOverhangingParts(w);
  ChooseCluster(w);
  GatherObject(w);
  RemoveOutliers(w);
  SmoothAndEstimateNormals(w);
  SceneFrame(w);
  Summarize(w);
  FreeSpace(w);
  Symmetry(w);
  return out;
}

PointCloud SegmentedScene::ObjectInCloudFrame() const {
  PointCloud cloud = Transformed(object_W, T_CW);
  cloud.sensor_origin = sensor_origin_C;  // exactly the input's, not twice round-tripped through W
  cloud.sensor_orientation = sensor_orientation_C;
  return cloud;
}

std::string SegmentedScene::Report() const {
  std::ostringstream s;
  s << std::fixed << std::setprecision(3);
  const Eigen::Vector3d e = extent_W();
  s << "S1: table plane n = (" << plane_C[0] << ", " << plane_C[1] << ", " << plane_C[2]
    << "), d = " << plane_C[3] << " m; object " << object_W.size() << " points (cluster " << chosen_cluster
    << " of " << clusters.size() << "), extent " << e.x() << " × " << e.y() << " × " << e.z() << " m in W, "
    << reduced_W.size() << " reduced observations, " << free_space_W.size() << " free-space points; "
    << std::setprecision(1) << timings.TotalMs() << " ms.";
  for (const auto& n : notes) s << " " << n << ".";
  return s.str();
}

}  // namespace vhgrasp::perception
