#pragma once
/// \file
/// Executing a grasp on a mesh (design §5 "Execution"): the one routine behind the planners' trial on the
/// estimated mesh and the ground truth on the true one. From the grasp pose G backed off along the approach
/// until the open hand is free (at least approach_start_m), a guarded move along the approach — as a robot
/// with a wrist force-torque sensor makes it — until a link touches the object or the table, or the TCP is
/// approach_overshoot_m past G; then the fingers close.

#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "vhgrasp/hand/closer.hpp"
#include "vhgrasp/hand/collision.hpp"
#include "vhgrasp/hand/hand_model.hpp"

namespace vhgrasp::quality {

/// Why the guarded move stopped.
enum class StopReason {
  kObject,        ///< a link touched the object
  kTable,         ///< a link reached the table plane first
  kOvershoot,     ///< the TCP went approach_overshoot_m past G without touching anything
  kStartBlocked,  ///< no free start within max_start_m behind G: not executed
};
/// "object", "table", "overshoot", "start_blocked".
std::string_view ToString(StopReason reason);

/// Moves the open hand (joint values q) from T_object_tcp along the TCP's z (the approach) by conservative
/// advancement — each step the smallest link distance, so the hand never passes through the surface — until a
/// link is within tolerance_m of the object, for at most max_travel_m. Returns the travel at contact, or
/// nothing when none within max_travel_m. The start must be free.
std::optional<double> ApproachUntilContact(const hand::HandModel& hand, const hand::HandCollision& collision,
                                           const Eigen::VectorXd& q, const Eigen::Isometry3d& T_object_tcp,
                                           double max_travel_m, double tolerance_m,
                                           const hand::HandCollision::StepQuery& query);

/// A move of the open hand (joint values q) along the approach from T_object_tcp that reaches the table
/// (n, d), n·p + d ≥ 0 above it, gets only lower: the travel in [0, max_travel_m] at which it first reaches
/// it (bisection to tolerance_m), max_travel_m when it never does, and nothing when it starts below it.
std::optional<double> TravelUntilPlane(const hand::HandModel& hand, const Eigen::Vector4d& table,
                                       const Eigen::Isometry3d& T_object_tcp, const Eigen::VectorXd& q,
                                       double max_travel_m, double tolerance_m);

struct Execution {
  StopReason stop = StopReason::kStartBlocked;
  double start_back_m = 0.0;         ///< how far behind G the guarded move started
  double approach_distance_m = 0.0;  ///< how far the TCP travelled from there
  /// Where the fingers started closing (closing.T_object_tcp: where they ended, raised by the wrist's lift).
  Eigen::Isometry3d T_object_tcp = Eigen::Isometry3d::Identity();
  hand::ClosingResult closing;  ///< empty (starts_in_collision) when the start was blocked
  bool executed() const { return stop != StopReason::kStartBlocked; }
};

/// Executes grasps of one hand on one object. Immutable, thread-safe; hand and object must outlive it.
class GraspExecutor {
 public:
  struct Options {
    /// The guarded move starts at least this far behind G [m] (more when the open hand is not free there).
    double approach_start_m = 0.05;
    /// A start that cannot be freed within this distance behind G is a failure [m].
    double max_start_m = 0.10;
    /// Step of the search for a free start [m].
    double start_step_m = 0.005;
    /// The move stops this far past G when nothing was touched [m].
    double approach_overshoot_m = 0.02;
    /// Touching: a link within this distance of the object [m].
    double contact_tolerance_m = 0.0005;
    /// Back-off from the touch before closing [m]: the object does not move in this model, so a palm left
    /// farther than the closer's contact distance never touches; small on purpose.
    double retreat_m = 0.0005;
    /// Closing (its preshape is each execution's).
    hand::Closer::Options closer;
    void Validate() const;
  };

  /// object: the mesh in its own frame. A closed (watertight) mesh also counts a hand inside it as in
  /// collision; an open one is tested at its surface only (inside_test() says which).
  GraspExecutor(const hand::HandModel& hand, const meshing::CollisionMesh& object, Options options);
  const Options& options() const { return options_; }
  bool inside_test() const { return inside_test_; }

  /// Executes the grasp with TCP pose G = T_object_tcp and the preshape (a name in the hand file) against the
  /// object, the table (n, d) with n·p + d ≥ 0 above it, in the object frame, when given. Throws
  /// InvalidArgument for an unknown preshape.
  Execution Execute(const Eigen::Isometry3d& T_object_tcp, const std::string& preshape,
                    const std::optional<Eigen::Vector4d>& table = std::nullopt) const;

  /// Whether the open hand (preshape joint values q) at T_object_tcp intersects the object (surface, or
  /// inside a closed mesh) or reaches below the table.
  bool Blocked(const Eigen::Isometry3d& T_object_tcp, const Eigen::VectorXd& q,
               const std::optional<Eigen::Vector4d>& table) const;

 private:
  const hand::HandModel& hand_;
  const meshing::CollisionMesh& object_;
  Options options_;
  std::map<std::string, hand::Closer> closers_;
  bool inside_test_ = false;
  Eigen::Vector3d box_lo_ = Eigen::Vector3d::Zero(),
                  box_hi_ = Eigen::Vector3d::Zero();  ///< the mesh's bounds
};

}  // namespace vhgrasp::quality
