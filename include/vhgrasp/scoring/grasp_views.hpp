#pragma once
/// \file
/// The network's inputs for a plan's candidates: each grasp's 2 × 32³ voxel view of the estimate and its 12
/// pose numbers (features::VoxelView), built from what S3 made. One function for the data generator's
/// samples and for S6 at inference, so that a network sees at run time exactly what it was trained on.

#include <vector>

#include "vhgrasp/core/grasp.hpp"
#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/features/voxel_view.hpp"
#include "vhgrasp/scoring/scorer.hpp"

namespace vhgrasp::scoring {

/// The views of one estimate: the GPIS of context.model, every segmented object point and every touch as
/// the observed points, the centre the estimated mesh's volume centroid, in the axes of W. Built once per
/// scene (the fast path's caches); Compute is const and thread-safe. The context must outlive it.
class GraspViews {
 public:
  /// The settings every view is made with (VoxelView's defaults, the fast path).
  static features::VoxelView::Options ViewOptions();

  /// Throws InvalidArgument when the context has no observed point or an empty mesh. view: ViewOptions()
  /// unless a caller measures another (the exact path).
  explicit GraspViews(const ScoringContext& context, const ThreadPool* pool = nullptr,
                      const features::VoxelView::Options& view = ViewOptions());
  /// grasps.size() × VoxelView::kFloatsPerView floats into voxels, × 12 into pose, in grasp order.
  void Compute(const std::vector<Grasp>& grasps, float* voxels, float* pose,
               const ThreadPool* pool = nullptr) const;
  const Eigen::Vector3d& centre_W() const { return centre_W_; }

 private:
  Eigen::Matrix3Xd observed_W_;
  Eigen::Vector3d centre_W_;
  features::VoxelView view_;
};

}  // namespace vhgrasp::scoring
