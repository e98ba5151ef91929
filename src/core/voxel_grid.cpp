#include "vhgrasp/core/voxel_grid.hpp"

#include <string>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp {

VoxelGrid VoxelGrid::Zeros(int channels, int d, int h, int w, double voxel_size_m,
                           const Eigen::Isometry3d& pose) {
  if (channels <= 0 || d <= 0 || h <= 0 || w <= 0 || !(voxel_size_m > 0.0)) {
    throw InvalidArgument("VoxelGrid::Zeros: channels, D, H, W and voxel_size_m must be > 0; got " +
                          std::to_string(channels) + ", " + std::to_string(d) + ", " + std::to_string(h) +
                          ", " + std::to_string(w) + ", " + FormatValue(voxel_size_m));
  }
  VoxelGrid grid;
  grid.channels = channels;
  grid.dims_dhw = {d, h, w};
  grid.voxel_size_m = voxel_size_m;
  grid.pose = pose;
  grid.data.assign(static_cast<std::size_t>(channels) * d * h * w, 0.0F);
  return grid;
}

}  // namespace vhgrasp
