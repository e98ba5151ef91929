#pragma once
/// \file
/// VoxelGrid: a dense multi-channel grid of float values with a pose (design §4, §2 "Voxel view indexing").

#include <Eigen/Geometry>
#include <array>
#include <vector>

namespace vhgrasp {

/// Channels × D × H × W floats, element [c][d][h][w] at data[((c·D + d)·H + h)·W + w]. W runs along the grid
/// frame's x, H along y, D along z. The grid frame's origin is the outer corner of voxel (0, 0, 0), so voxel
/// (w, h, d) has its centre at pose · ((w + ½)·s, (h + ½)·s, (d + ½)·s).
struct VoxelGrid {
  int channels = 0;
  std::array<int, 3> dims_dhw = {0, 0, 0};                 ///< D, H, W
  double voxel_size_m = 0.0;                               ///< s
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< grid frame in its parent frame
  std::vector<float> data;

  /// A zero-filled grid. Throws InvalidArgument on non-positive sizes.
  static VoxelGrid Zeros(int channels, int d, int h, int w, double voxel_size_m,
                         const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity());

  std::size_t Index(int c, int d, int h, int w) const {
    return ((static_cast<std::size_t>(c) * dims_dhw[0] + d) * dims_dhw[1] + h) * dims_dhw[2] + w;
  }
  float& at(int c, int d, int h, int w) { return data[Index(c, d, h, w)]; }
  float at(int c, int d, int h, int w) const { return data[Index(c, d, h, w)]; }
  /// Centre of voxel (d, h, w) in the parent frame.
  Eigen::Vector3d VoxelCenter(int d, int h, int w) const {
    return pose * (Eigen::Vector3d(w + 0.5, h + 0.5, d + 0.5) * voxel_size_m);
  }
};

}  // namespace vhgrasp
