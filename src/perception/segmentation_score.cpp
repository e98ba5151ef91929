#include "vhgrasp/perception/segmentation_score.hpp"

#include <algorithm>
#include <map>
#include <string>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp::perception {

void SegmentationScoreOptions::Validate() const {
  if (label_group < 1) throw InvalidArgument("SegmentationScoreOptions::label_group = 0; must be >= 1");
  if (!(min_iou > 0.0 && min_iou <= 1.0)) {
    throw InvalidArgument("SegmentationScoreOptions::min_iou = " + FormatValue(min_iou) +
                          "; must be in (0, 1]");
  }
  if (!(share > 0.0 && share <= 0.5)) {
    throw InvalidArgument("SegmentationScoreOptions::share = " + FormatValue(share) +
                          "; must be in (0, 0.5]");
  }
}

namespace {
std::size_t CountOf(const std::vector<ObjectSegmentation>& objects, bool ObjectSegmentation::*flag) {
  return static_cast<std::size_t>(
      std::count_if(objects.begin(), objects.end(), [flag](const ObjectSegmentation& o) { return o.*flag; }));
}
}  // namespace

std::size_t SegmentationScore::Recalled() const { return CountOf(objects, &ObjectSegmentation::recalled); }
std::size_t SegmentationScore::Split() const { return CountOf(objects, &ObjectSegmentation::split); }
std::size_t SegmentationScore::Merged() const { return CountOf(objects, &ObjectSegmentation::merged); }

SegmentationScore ScoreSegmentation(const std::vector<std::uint32_t>& labels,
                                    const std::vector<int>& cluster_of_point,
                                    const SegmentationScoreOptions& options) {
  options.Validate();
  if (labels.size() != cluster_of_point.size()) {
    throw InvalidArgument("ScoreSegmentation: " + std::to_string(labels.size()) + " labels but " +
                          std::to_string(cluster_of_point.size()) + " cluster indices; one each per point");
  }
  std::map<std::uint32_t, std::size_t> object_points;            // object id → labelled points
  std::map<int, std::size_t> cluster_points;                     // cluster → points
  std::map<std::pair<std::uint32_t, int>, std::size_t> overlap;  // (object, cluster) → shared points
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const std::uint32_t object = labels[i] / options.label_group;
    const int cluster = cluster_of_point[i];
    if (object != 0) ++object_points[object];
    if (cluster >= 0) ++cluster_points[cluster];
    if (object != 0 && cluster >= 0) ++overlap[{object, cluster}];
  }
  SegmentationScore score;
  for (const auto& [object, points] : object_points) {
    if (points < options.min_points) continue;
    ObjectSegmentation s;
    s.object = object;
    s.points = points;
    int holders = 0;
    std::size_t most = 0;
    int most_cluster = -1;
    for (auto it = overlap.lower_bound({object, -1}); it != overlap.end() && it->first.first == object;
         ++it) {
      const int cluster = it->first.second;
      const double shared = static_cast<double>(it->second);
      const double iou = shared / static_cast<double>(points + cluster_points[cluster] - it->second);
      if (iou > s.iou) {
        s.iou = iou;
        s.best_cluster = cluster;
      }
      if (shared >= options.share * static_cast<double>(points)) ++holders;
      if (it->second > most) {
        most = it->second;
        most_cluster = cluster;
      }
    }
    s.recalled = s.iou >= options.min_iou;
    s.split = holders >= 2;
    for (const auto& [other, other_points] : object_points) {
      if (other == object || other_points < options.min_points || most_cluster < 0) continue;
      const auto it = overlap.find({other, most_cluster});
      if (it != overlap.end() &&
          static_cast<double>(it->second) >= options.share * static_cast<double>(other_points)) {
        s.merged = true;
      }
    }
    score.objects.push_back(s);
  }
  return score;
}

}  // namespace vhgrasp::perception
