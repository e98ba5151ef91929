#pragma once
/// \file
/// S1 against a ground-truth segmentation: per labelled object, is there a cluster that covers it (IoU), and
/// was it split or merged with another object. Used by vhgrasp-segment --labels and the mOSD recall test.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace vhgrasp::perception {

struct SegmentationScoreOptions {
  /// Object id = label / label_group; id 0 is background (mOSD: 0 invalid, 1–9 table parts, 20–29 the first
  /// object's parts, 30–39 the second's, …, so 10). With 1, every non-zero label is an object.
  std::uint32_t label_group = 10;
  /// Objects with fewer labelled points are not scored.
  std::size_t min_points = 1000;
  /// An object is recalled when some cluster overlaps it with at least this intersection over union.
  double min_iou = 0.5;
  /// Split: two or more clusters each hold at least this share of the object's points. Merged: the cluster
  /// holding most of the object's points also holds at least this share of another scored object's points.
  double share = 0.25;

  /// Throws InvalidArgument naming the field.
  void Validate() const;
};

/// One labelled object.
struct ObjectSegmentation {
  std::uint32_t object = 0;  ///< label / label_group
  std::size_t points = 0;    ///< its labelled points
  int best_cluster = -1;     ///< the cluster of highest IoU with it, or −1 when no cluster touches it
  double iou = 0.0;          ///< that IoU
  bool recalled = false;     ///< iou ≥ min_iou
  bool split = false;
  bool merged = false;
};

struct SegmentationScore {
  std::vector<ObjectSegmentation> objects;  ///< every object of ≥ min_points, by id
  std::size_t Recalled() const;
  std::size_t Split() const;
  std::size_t Merged() const;
};

/// Scores clusters (cluster_of_point: per point, a cluster index or −1, as Segmenter::Run gives with
/// Options::label_points) against labels (per point, the same points). Throws InvalidArgument when the two
/// differ in size.
SegmentationScore ScoreSegmentation(const std::vector<std::uint32_t>& labels,
                                    const std::vector<int>& cluster_of_point,
                                    const SegmentationScoreOptions& options = {});

}  // namespace vhgrasp::perception
