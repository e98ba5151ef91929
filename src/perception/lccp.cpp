#include "lccp.hpp"

#include <pcl/segmentation/lccp_segmentation.h>
#include <pcl/segmentation/supervoxel_clustering.h>

#include <algorithm>
#include <map>
#include <optional>
#include <set>

#include "small_segments.hpp"

namespace vhgrasp::perception::detail {
namespace {

/// Segments of at most this many supervoxels are noise: merged into a neighbour (what PCL's LCCP example and
/// this project used, setMinSegmentSize(3)).
constexpr std::size_t kMinSegmentSupervoxels = 3;

}  // namespace

void MergeSmallSegments(std::map<std::uint32_t, std::uint32_t>& segment_of,
                        const std::multimap<std::uint32_t, std::uint32_t>& adjacency, std::size_t min_size) {
  std::map<std::uint32_t, std::uint32_t> name;  // PCL's segment label -> smallest supervoxel label in it
  for (const auto& [sv, seg] : segment_of) name.emplace(seg, sv);  // supervoxels visited in ascending order
  for (auto& [sv, seg] : segment_of) seg = name[seg];
  for (bool merged = true; merged;) {
    merged = false;
    std::map<std::uint32_t, std::size_t> size;
    for (const auto& [sv, seg] : segment_of) ++size[seg];
    std::map<std::uint32_t, std::set<std::uint32_t>> neighbours;
    for (const auto& [a, b] : adjacency) {
      const auto ia = segment_of.find(a), ib = segment_of.find(b);
      if (ia == segment_of.end() || ib == segment_of.end() || ia->second == ib->second) continue;
      neighbours[ia->second].insert(ib->second);
      neighbours[ib->second].insert(ia->second);
    }
    std::map<std::uint32_t, std::uint32_t> into;  // merged segment -> where it went
    std::set<std::uint32_t> grown;
    for (const auto& [seg, n] : size) {
      if (n > min_size || grown.count(seg) > 0) continue;
      std::optional<std::uint32_t> best;
      for (const std::uint32_t other : neighbours[seg]) {
        if (into.count(other) > 0 || size[other] < n) continue;
        if (!best || size[other] > size[*best]) best = other;  // ascending names: ties keep the smallest
      }
      if (!best) continue;
      into[seg] = *best;
      size[*best] += n;
      grown.insert(*best);
      merged = true;
    }
    for (auto& [sv, seg] : segment_of) {
      if (const auto it = into.find(seg); it != into.end()) seg = it->second;
    }
  }
}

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
  // PCL's own small-segment filter (setMinSegmentSize) walks its graph's vertices in the order of their
  // heap addresses (boost::setS) and breaks ties by segment labels numbered in that order: the same scene
  // gave one 358-point patch or a 299 + 59 split depending on what the process had allocated before (a glibc
  // malloc tunable, a longer argv[0], a second thread). LCCP itself only classifies the junctions and groups
  // the supervoxels over convex ones (connected components: independent of that order); segments of at most
  // kMinSegmentSupervoxels supervoxels are then merged here (MergeSmallSegments), in an order fixed by
  // supervoxel labels.
  lccp.setMinSegmentSize(0);
  lccp.setInputSupervoxels(clusters, adjacency);
  lccp.segment();
  std::map<std::uint32_t, std::uint32_t> segment_of;  // supervoxel label -> segment
  lccp.getSupervoxelToSegmentMap(segment_of);
  MergeSmallSegments(segment_of, adjacency, kMinSegmentSupervoxels);

  // getLabeledCloud keeps the input's order: point i of points carries its supervoxel's label (0: none).
  const auto labelled = supervoxels.getLabeledCloud();
  std::map<std::uint32_t, std::vector<int>> by_label;  // ordered: deterministic patch order
  for (std::size_t i = 0; i < labelled->size() && i < indices.size(); ++i) {
    const auto it = segment_of.find((*labelled)[i].label);
    if (it != segment_of.end()) by_label[it->second].push_back(indices[i]);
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
