#pragma once
/// \file
/// The step both planners share (design §5, after Simox's grasp planner): the open hand placed outside the
/// estimated mesh on an approach line, moved along its approach until it touches, backed off a little, the
/// fingers closed on the mesh, and the wrench-space quality ε computed.

#include <Eigen/Geometry>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vhgrasp/core/grasp.hpp"
#include "vhgrasp/core/triangle_mesh.hpp"
#include "vhgrasp/hand/closer.hpp"
#include "vhgrasp/hand/hand_model.hpp"
#include "vhgrasp/quality/execution.hpp"

namespace vhgrasp::planning {

/// What became of one hypothesis.
enum class TrialOutcome {
  kAccepted,           ///< in force closure with ε ≥ the minimum quality
  kNoContact,          ///< the open hand reached the target without touching the mesh
  kStartsInCollision,  ///< the backed-off open hand intersects the mesh (a non-convex approach)
  kBelowObstacle,      ///< the open hand at the closing pose reaches below the obstacle plane (the table)
  kNoContacts,         ///< the fingers closed without touching
  kNotForceClosure,    ///< closed, but the contacts are not in force closure
  kLowQuality,         ///< in force closure, ε below the minimum quality
  kDuplicate,          ///< accepted, but too close to a grasp kept before it
};
std::string_view ToString(TrialOutcome outcome);

/// Counts of outcomes over a planner run, in a fixed order.
using OutcomeCounts = std::map<std::string, int>;

/// One hypothesis: approach the mesh, close, score. Immutable after construction and thread-safe; the mesh,
/// its collision structure and the hand are shared by every call.
class GraspTrial {
 public:
  struct Options {
    /// Executing a hypothesis: quality::GraspExecutor, the routine the ground truth runs too (free start
    /// behind the first-touch pose, guarded move, a small back-off, close). Its retreat_m is small on
    /// purpose: the object does not move in this model, so fingers cannot pull it into the palm, and a palm
    /// left farther than the closer's contact distance never touches (on a 7 × 14 cm cylinder with the
    /// five-finger hand, 5 mm kept 5 of 160 skeleton hypotheses, 0.5 mm 42 of 96).
    quality::GraspExecutor::Options execution;
    /// Grasps with ε (Ferrari–Canny L1, about the mesh's volume centroid) below this are rejected.
    double min_quality = 0.0;
    /// Optional plane (n, d) in the planning frame the open hand must stay above, n·p + d ≥ 0: with the table
    /// given, hypotheses under or into it are dropped before the (costly) closing, and it stops the guarded
    /// move. The pipeline sets z = 0 of W.
    std::optional<Eigen::Vector4d> obstacle_plane;
    void Validate() const;
  };

  /// mesh: the estimated surface in the planning frame (W), closed and outward-facing. The hand must outlive
  /// the trial. Throws InvalidArgument for a mesh without faces or invalid options.
  GraspTrial(const hand::HandModel& hand, const TriangleMesh& mesh, Options options);
  ~GraspTrial();
  GraspTrial(const GraspTrial&) = delete;
  GraspTrial& operator=(const GraspTrial&) = delete;

  struct Result {
    TrialOutcome outcome = TrialOutcome::kNoContact;
    Grasp grasp;  ///< filled when closed (outcome kNotForceClosure or later)
  };

  /// Finds G, the TCP pose on the line through target along R.col(2) (the approach, z of the TCP frame) where
  /// the open hand (preshape), coming from outside the mesh, first touches it (or the obstacle plane, when a
  /// descending approach reaches that first); executes the grasp from G
  /// (quality::GraspExecutor, as the ground truth does) and scores it. R: the TCP axes in the planning frame
  /// (orthonormal, right-handed). planner names the planner in the grasp.
  Result Run(const Eigen::Vector3d& target, const Eigen::Matrix3d& R, const std::string& preshape,
             const std::string& planner) const;

  const hand::HandModel& hand() const { return hand_; }
  const TriangleMesh& mesh() const;
  const Eigen::Vector3d& centre() const { return centre_; }  ///< volume centroid of the mesh (o)
  double lambda() const { return lambda_; }                  ///< torque scale about o

 private:
  struct Impl;
  const hand::HandModel& hand_;
  Options options_;
  Eigen::Vector3d centre_;
  double lambda_ = 1.0;
  double hand_front_m_ = 0.0;  ///< farthest open-hand geometry ahead of the TCP along the approach
  std::unique_ptr<const Impl> impl_;
};

/// Whether a grasp is at least min_distance_m or min_angle_rad away (TCP position, or rotation angle) from
/// every grasp in kept. roll_period 2 (HandRollPeriod): a grasp and its half-turn about the approach are the
/// same grasp, so the angle is to the nearer of the two.
bool IsDistinct(const Grasp& grasp, const std::vector<Grasp>& kept, double min_distance_m,
                double min_angle_rad, int roll_period = 1);

/// 2 when a half-turn about the approach axis (the TCP's z) leaves the hand's geometry unchanged in every
/// preshape, closed and half-closed — a symmetric parallel jaw, whose grasp and its half-turn put the same
/// pads on the same points — otherwise 1. Planners then sample rolls over half a turn and take the two for
/// one grasp (the duplicate rule), instead of closing the same grasp twice. Vertices of the hand's geometry
/// (8-segment cylinders) must map onto vertices within 0.1 mm.
int HandRollPeriod(const hand::HandModel& hand);

/// The hand's opening [m]: the hand file's aperture_m, or, when it has none, the extent along the TCP's
/// closing axis (y) of the open hand's geometry ahead of the palm (z > 0 in the TCP frame). Used to scale
/// planner thresholds with the hand.
double HandAperture(const hand::HandModel& hand);

}  // namespace vhgrasp::planning
