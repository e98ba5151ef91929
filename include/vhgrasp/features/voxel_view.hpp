#pragma once
/// \file
/// S6 input: the grasp-aligned voxel view of the GPIS and the grasp's pose relative to the object (design §2,
/// §5 "Voxel view").

#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/gpis/gpis.hpp"

namespace vhgrasp::features {

/// A 32³ grid of side 0.30 m with the grasp frame's axes and the TCP at its centre; element [c][d][h][w] is
/// the voxel centred at TCP + (w − 15.5)·s·x̂ + (h − 15.5)·s·ŷ + (d − 15.5)·s·ẑ, s = side / 32. Channel 0: the
/// GPIS mean f there, clamped to [−1, 1]; channel 1: the distance to the closest observed surface point
/// (every segmented object point and every touch), clamped to 0.15 m and divided by it. The pose input: the
/// top three rows (row-major, 12 numbers) of T_OG, the grasp G relative to a frame O at the object centre o
/// with the model frame's axes. Immutable after construction; Compute is const and thread-safe.
///
/// Two paths. Exact: the GPIS at every voxel centre and a kd-tree nearest neighbour. Fast: the GPIS mean
/// cached once per scene on a grid over the region voxel views can reach, read by trilinear interpolation,
/// and grids of nearest observed points — a fine one in a band around the points, a coarse one over the
/// whole region — whose entries at the voxel's 8 cell corners are the candidates the exact distance is taken
/// to; they agree within 0.02 (channel 0) and 1 mm (channel 1, before scaling) at 99 % of voxels (tested).
class VoxelView {
 public:
  static constexpr int kCells = 32;
  static constexpr int kChannels = 2;
  static constexpr int kPoseFeatures = 12;
  static constexpr int kFloatsPerView = kChannels * kCells * kCells * kCells;

  struct Options {
    double side_m = 0.30;                 ///< the cube's side [m]
    double distance_clamp_m = 0.15;       ///< channel 1 saturates here [m]
    bool fast = true;                     ///< cached fields (true) or exact evaluation at every voxel (false)
    double field_resolution_m = 0.015;    ///< fast path: spacing of the cached GPIS mean [m]
    double distance_resolution_m = 0.02;  ///< fast path: spacing of the coarse nearest-point grid [m]
    /// Fast path near the points: two finer nearest-point grids over the points' bounding box grown by their
    /// radius, filled by each point marking the nodes within that radius of it [m]. A voxel takes the finest
    /// grid whose 8 cell corners all have a point.
    double band_resolution_m = 0.0025;
    double band_radius_m = 0.015;
    double outer_band_resolution_m = 0.005;
    double outer_band_radius_m = 0.04;
    /// Fast path: the cached region is the observations' bounding box grown by this much; voxels outside it
    /// are evaluated exactly (0: side·√3/2 + 0.05 m, which covers a grasp within 5 cm of the object) [m].
    double cache_margin_m = 0.0;
    void Validate() const;
  };

  /// model: a fitted GPIS in some frame F (W in the pipeline); observed: every observed surface point in F;
  /// centre: the object centre o in F. Throws InvalidArgument for no observed point or invalid options.
  /// pool: builds the fast path's cache (none: the calling thread); nothing depends on it.
  VoxelView(const gpis::Model& model, const Eigen::Matrix3Xd& observed, const Eigen::Vector3d& centre,
            Options options, const ThreadPool* pool = nullptr);
  ~VoxelView();
  VoxelView(const VoxelView&) = delete;
  VoxelView& operator=(const VoxelView&) = delete;

  /// Views of the grasps (TCP poses in F): writes grasps.size() × kFloatsPerView floats to voxels and
  /// grasps.size() × 12 to pose, in grasp order. pool: as the constructor's.
  void Compute(const std::vector<Eigen::Isometry3d>& grasps, float* voxels, float* pose,
               const ThreadPool* pool = nullptr) const;

  /// The 12 pose numbers of a grasp (T_OG's top three rows, row-major).
  std::array<float, kPoseFeatures> PoseFeatures(const Eigen::Isometry3d& grasp) const;
  /// The centre of voxel (d, h, w) of a view.
  Eigen::Vector3d VoxelCentre(const Eigen::Isometry3d& grasp, int d, int h, int w) const;
  const Options& options() const { return options_; }

 private:
  struct Impl;
  const gpis::Model& model_;
  Eigen::Vector3d centre_;
  Options options_;
  std::unique_ptr<const Impl> impl_;
};

}  // namespace vhgrasp::features
