#include "lccp.hpp"

#include <pcl/segmentation/lccp_segmentation.h>
#include <pcl/segmentation/supervoxel_clustering.h>

#include <algorithm>
#include <map>

namespace vhgrasp::perception::detail {

std::vector<std::vector<int>> LccpPatches(const pcl::PointCloud<pcl::PointXYZ>& cloud,
                                          const std::vector<int>& indices, const LccpParameters& parameters) {
  auto points = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  points->resize(indices.size());
  for (std::size_t i = 0; i < indices.size(); ++i) (*points)[i] = cloud[static_cast<std::size_t>(indices[i])];
  if (points->empty()) return {};

  pcl::SupervoxelClustering<pcl::PointXYZ> supervoxels(static_cast<float>(parameters.voxel_resolution_m),
                                                       static_cast<float>(parameters.seed_resolution_m));
  // The points are in metres in any frame; the single-camera transform assumes a sensor at the origin.
  supervoxels.setUseSingleCameraTransform(false);
  supervoxels.setInputCloud(points);
  supervoxels.setColorImportance(0.0f);
  supervoxels.setSpatialImportance(1.0f);
  supervoxels.setNormalImportance(4.0f);
  std::map<std::uint32_t, pcl::Supervoxel<pcl::PointXYZ>::Ptr> clusters;
  supervoxels.extract(clusters);
  if (clusters.empty()) return {};
  std::multimap<std::uint32_t, std::uint32_t> adjacency;
  supervoxels.getSupervoxelAdjacency(adjacency);

  pcl::LCCPSegmentation<pcl::PointXYZ> lccp;
  lccp.setConcavityToleranceThreshold(static_cast<float>(parameters.concavity_tolerance_deg));
  lccp.setSanityCheck(true);
  // The plain convexity criterion (k = 0): the extended one (k = 1, a junction is convex only if the
  // neighbours agree) cut the 90° edges of boxes and cylinders into separate patches on clean depth data, and
  // recalled 41 of the 46 labelled mOSD objects against k = 0's 42.
  lccp.setKFactor(0);
  lccp.setSmoothnessCheck(true, static_cast<float>(parameters.voxel_resolution_m),
                          static_cast<float>(parameters.seed_resolution_m), 0.1f);
  lccp.setMinSegmentSize(3);
  lccp.setInputSupervoxels(clusters, adjacency);
  lccp.segment();

  // getLabeledCloud keeps the input's order: point i of points carries its supervoxel's label (0: none).
  const auto labelled = supervoxels.getLabeledCloud();
  lccp.relabelCloud(*labelled);
  std::map<std::uint32_t, std::vector<int>> by_label;  // ordered: deterministic patch order
  for (std::size_t i = 0; i < labelled->size() && i < indices.size(); ++i) {
    const std::uint32_t label = (*labelled)[i].label;
    if (label != 0) by_label[label].push_back(indices[i]);
  }
  std::vector<std::vector<int>> patches;
  patches.reserve(by_label.size());
  for (auto& [label, members] : by_label) {
    std::sort(members.begin(), members.end());
    patches.push_back(std::move(members));
  }
  return patches;
}

}  // namespace vhgrasp::perception::detail
