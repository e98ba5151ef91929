#pragma once
/// \file
/// Collision and distance queries between a hand's geometry and an object mesh (FCL), for closing and
/// filtering.

#include <Eigen/Geometry>
#include <limits>
#include <utility>
#include <vector>

#include "vhgrasp/core/triangle_mesh.hpp"
#include "vhgrasp/hand/hand_model.hpp"
#include "vhgrasp/meshing/collision_mesh.hpp"

namespace vhgrasp::hand {

/// The distance between one link's geometry and the object.
struct LinkDistance {
  double distance_m = 0.0;  ///< ≥ 0 when apart; 0 (or below) when touching or intersecting
  bool colliding = false;
  Eigen::Vector3d point_on_link =
      Eigen::Vector3d::Zero();  ///< nearest points, object frame (valid when apart)
  Eigen::Vector3d point_on_object = Eigen::Vector3d::Zero();
  int face = -1;  ///< object face nearest to the link
  /// false when distance_m is only a lower bound (HandCollision::Distance's relative_error, link apart)
  bool exact = true;
};

/// Queries for one hand against one object. Poses are the hand base link's frame in the object's frame.
/// Const and thread-safe.
class HandCollision {
 public:
  HandCollision(const HandModel& hand, const meshing::CollisionMesh& object);

  /// Whether any link intersects the object.
  bool InCollision(const Eigen::Isometry3d& T_object_base, const Eigen::VectorXd& joint_values) const;
  /// Whether one link intersects the object.
  bool LinkInCollision(int link, const Eigen::Isometry3d& T_object_base,
                       const Eigen::VectorXd& joint_values) const;
  /// Distance and nearest points of one link (minimum over its shapes); colliding (distance 0) when a shape
  /// meets the surface. A link without shapes is infinitely far. relative_error = 0: exact. relative_error
  /// = e > 0: a lower bound d with true / (1 + e) ≤ d ≤ true, far cheaper when the link is far from a dense
  /// mesh (the search skips triangles that cannot be nearer by that factor); the nearest points are then
  /// those of a triangle at most (1 + e)·true away. Capsules use a closed-form segment–triangle leaf test
  /// inside FCL's traversal, other shapes FCL's GJK. Throws InvalidArgument for relative_error < 0.
  LinkDistance Distance(int link, const Eigen::Isometry3d& T_object_base, const Eigen::VectorXd& joint_values,
                        double relative_error = 0.0) const;
  /// How StepDistance queries a link.
  struct StepQuery {
    double far_distance_m = 0.005;    ///< a link last found farther than this gets a lower bound only
    double far_relative_error = 0.5;  ///< within this factor (Distance's relative_error)
    double exact_within_m = 0.001;    ///< a bound this small is replaced by the exact distance
  };
  /// The distance for a conservative-advancement step (closing, approaching): a link last found farther than
  /// far_distance_m (last_distance_m; NaN: never queried) gets a cheap lower bound within the factor
  /// 1 + far_relative_error, a nearer one its exact distance, and so does a bound within exact_within_m (to
  /// decide contact). Updates last_distance_m; adds the queries made to *queries when given.
  LinkDistance StepDistance(int link, const Eigen::Isometry3d& T_object_base,
                            const Eigen::VectorXd& joint_values, const StepQuery& query,
                            double& last_distance_m, int* queries = nullptr) const;
  /// Distance from a point (object frame) to the object, with the nearest object point and face; with
  /// max_distance_m, only within that (meshing::CollisionMesh::PointDistance).
  meshing::SurfaceDistance PointDistance(
      const Eigen::Vector3d& point, double max_distance_m = std::numeric_limits<double>::infinity()) const;
  /// Whether any link reaches below the plane n·p + d < 0 (n unit, in the object frame), e.g. the table.
  bool BelowPlane(const Eigen::Vector4d& plane, const Eigen::Isometry3d& T_object_base,
                  const Eigen::VectorXd& joint_values) const;

 private:
  const HandModel& hand_;
  const meshing::CollisionMesh& object_;
};

/// Signed distance of one link's geometry (T_frame_link: the link frame) from the plane n·p + d = 0 (n unit,
/// in the same frame): the smallest n·p + d over its shapes, closed form per primitive; < 0 where the link
/// reaches below it. A link without shapes is infinitely far.
double LinkPlaneDistance(const Link& link, const Eigen::Vector4d& plane,
                         const Eigen::Isometry3d& T_frame_link);

/// Signed distance between two links' geometry (T_frame_a, T_frame_b: the link frames in one frame): the
/// smallest over their shape pairs; < 0 where they interpenetrate (minus the penetration depth). Spheres and
/// capsules in closed form (their axes' distance less both radii); pairs with a box or a cylinder through
/// FCL's GJK, and its EPA penetration depth when they meet. A link without shapes is infinitely far.
double LinkLinkDistance(const Link& a, const Eigen::Isometry3d& T_frame_a, const Link& b,
                        const Eigen::Isometry3d& T_frame_b);

/// The pairs of links (first < second) a closing keeps apart (design §5, self-collision): both have
/// shapes, their joint chains share no joint (different fingers, the thumb and a finger, a distal phalanx
/// and the palm: they move independently), they are not a joint's parent and child (a proximal phalanx
/// meets the palm at its joint by design), and they are farther apart than min_distance_m at joint_values
/// (the preshape: links that start touching are the hand's design, not a collision).
std::vector<std::pair<int, int>> SelfCollisionPairs(const HandModel& hand,
                                                    const Eigen::VectorXd& joint_values,
                                                    double min_distance_m);

/// The smallest LinkLinkDistance over the pairs at these link poses (HandModel::LinkPoses; +∞ for no pairs).
double SelfDistance(const HandModel& hand, const std::vector<std::pair<int, int>>& pairs,
                    const std::vector<Eigen::Isometry3d>& link_poses);

/// Whether any link of the hand at T_frame_base with these joint values reaches below the plane n·p + d < 0
/// (n unit, in the same frame), e.g. the table. Needs no object. Thread-safe.
bool HandBelowPlane(const HandModel& hand, const Eigen::Vector4d& plane,
                    const Eigen::Isometry3d& T_frame_base, const Eigen::VectorXd& joint_values);

}  // namespace vhgrasp::hand
