#pragma once
// Private to perception: PCL's supervoxels + LCCP on a set of points, kept out of segmenter.cpp (its own
// translation unit: the supervoxel and LCCP headers are heavy to compile).

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <vector>

namespace vhgrasp::perception::detail {

struct LccpParameters {
  double voxel_resolution_m = 0.005;
  double seed_resolution_m = 0.015;
  double concavity_tolerance_deg = 15.0;
};

/// Splits the given points of cloud into locally convex connected patches: supervoxels (spatial and normal
/// distance; the cloud has no colour here), then LCCP's merge of supervoxels across convex or nearly flat
/// junctions, with the sanity and smoothness criteria (Stein et al. 2014). Returns, per patch, the
/// indices (into cloud) of its points, each sorted; points no supervoxel took are left out. Deterministic.
std::vector<std::vector<int>> LccpPatches(const pcl::PointCloud<pcl::PointXYZ>& cloud,
                                          const std::vector<int>& indices, const LccpParameters& parameters);

}  // namespace vhgrasp::perception::detail
