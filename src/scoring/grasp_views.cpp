#include "vhgrasp/scoring/grasp_views.hpp"

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"

namespace vhgrasp::scoring {

namespace {

Eigen::Matrix3Xd Observed(const ScoringContext& c) {
  const Eigen::Index n = c.object_W.size();
  Eigen::Matrix3Xd out(3, n + static_cast<Eigen::Index>(c.contacts_W.size()));
  out.leftCols(n) = c.object_W.points.cast<double>();
  for (std::size_t i = 0; i < c.contacts_W.size(); ++i)
    out.col(n + static_cast<Eigen::Index>(i)) = c.contacts_W[i].point;
  if (out.cols() == 0) throw InvalidArgument("GraspViews: no observed point (no object point, no touch)");
  return out;
}

Eigen::Vector3d Centre(const ScoringContext& c) {
  if (c.mesh_W.num_faces() == 0) throw InvalidArgument("GraspViews: the estimated mesh has no face");
  return meshing::VolumeCentroid(c.mesh_W);
}

}  // namespace

features::VoxelView::Options GraspViews::ViewOptions() { return features::VoxelView::Options{}; }

GraspViews::GraspViews(const ScoringContext& context, const ThreadPool* pool,
                       const features::VoxelView::Options& view)
    : observed_W_(Observed(context)),
      centre_W_(Centre(context)),
      view_(context.model, observed_W_, centre_W_, view, pool) {}

void GraspViews::Compute(const std::vector<Grasp>& grasps, float* voxels, float* pose,
                         const ThreadPool* pool) const {
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(grasps.size());
  for (const Grasp& g : grasps) poses.push_back(g.pose_W);
  view_.Compute(poses, voxels, pose, pool);
}

}  // namespace vhgrasp::scoring
