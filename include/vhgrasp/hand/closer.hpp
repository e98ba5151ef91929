#pragma once
/// \file
/// Closing a hand on an object until contact, with adaptive underactuation (design §5 "Hand and closing").

#include <Eigen/Geometry>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "vhgrasp/core/contact.hpp"
#include "vhgrasp/hand/collision.hpp"
#include "vhgrasp/hand/hand_model.hpp"

namespace vhgrasp::hand {

struct ClosingResult {
  bool starts_in_collision =
      false;  ///< the open hand already intersects the object or the obstacle: not closed
  std::vector<double> actuator_values;  ///< at the end
  Eigen::VectorXd joint_values;
  std::vector<Contact> contacts;  ///< on the object, object frame, outward normals from the mesh, link names
  /// The smallest distance between two links the closing keeps apart (SelfCollisionPairs) at the end [m];
  /// +∞ for a hand without such pairs. A chain blocked by another stops between half the contact distance
  /// and all of it from it, so this is never below contact_distance_m / 2 (less rounding).
  double self_distance_m = std::numeric_limits<double>::infinity();
  int distance_queries = 0;
  /// How far the wrist yielded along the obstacle plane's normal while closing (HandModel::wrist_lift_m) [m].
  double wrist_lift_m = 0.0;
  /// The TCP at the end, object frame: the start raised by wrist_lift_m along the plane's normal.
  Eigen::Isometry3d T_object_tcp = Eigen::Isometry3d::Identity();
};

/// Closes every actuator from the preshape toward `closed`. Each joint follows its actuator until a link it
/// carries touches the object: a link that touches stops the joints up to it (in its actuator), while joints
/// distal to it keep closing; an actuator ends when all its joints are blocked or at their limits
/// (Simox-style adaptive closing). Motion is by conservative advancement: each step is the link's distance to
/// the object over a bound on its points' speed, capped at max_step_rad, so no contact is stepped over and
/// the contact angle is found to within the contact distance. Links of chains that share no joint (the
/// thumb and a finger, two fingers: SelfCollisionPairs) are kept apart the same way, a closed-form or
/// shape–shape distance over the sum of their speed bounds: a chain blocked by another stops like one
/// blocked by the object, without an object contact. Contacts: the nearest object point of every
/// link within contact_distance_m; for pads, points sampled over the pad's face and kept where they lie
/// within that distance, reduced to the corners of their overlap. Const and thread-safe.
class Closer {
 public:
  struct Options {
    /// Largest actuator step [rad or m], in (0, 1]. Steps are conservative (never past a contact), so this
    /// only bounds how far one step goes in free space; the contact angle's resolution comes from
    /// contact_distance_m: a link stops between half of it and all of it from the object (1 mm at 9 cm from
    /// the axis is 0.011 rad). 0.2 rad took 101 distance queries to close the five-finger hand on a
    /// cylinder where 0.02 took 386; 0.4 takes fewer still (docs/benchmarks.md).
    double max_step_rad = 0.4;
    double contact_distance_m = 0.001;  ///< a link this close to the object touches it
    /// A link last found farther than far_distance_m [m] is queried for a lower bound only,
    /// within the factor 1 + far_relative_error (HandCollision::Distance): far from a dense mesh that costs
    /// a few µs where an exact query costs ~100 (a finger lying along a 16 k-face cylinder). Nearer links are
    /// queried exactly. far_relative_error = 0 makes every query exact.
    double far_distance_m = 0.005;
    double far_relative_error = 0.5;
    int pad_samples = 5;  ///< samples per side of a pad's face
    std::string preshape = "open";
    /// The most the wrist may yield upward near the obstacle plane [m], in [0, 0.1]; unset: the hand's
    /// HandModel::wrist_lift_m.
    std::optional<double> wrist_lift_m;
    void Validate() const;
  };

  Closer(const HandModel& hand, Options options);
  explicit Closer(const HandModel& hand);

  /// T_object_tcp: the TCP frame in the object's frame. obstacle_plane: (n, d) in the object frame, the hand
  /// must stay above n·p + d = 0 (a table): a start below it is starts_in_collision; while closing a link
  /// may slide along it, and where the motion would take a link below it, the hand rises along the plane's
  /// normal instead (a compliant wrist, up to wrist_lift_m in all, in steps of at most 5 mm that take no link
  /// into the object), and beyond that the joints up to that link stop (as at the object, distal joints
  /// keep closing). A touch of the table is not a contact.
  ClosingResult Close(const meshing::CollisionMesh& object, const Eigen::Isometry3d& T_object_tcp,
                      const std::optional<Eigen::Vector4d>& obstacle_plane = std::nullopt) const;

 private:
  const HandModel& hand_;
  Options options_;
  /// Per link, per joint of its chain (root first): bound on the distance of the link's geometry from the
  /// joint's axis.
  std::vector<std::vector<double>> link_reach_m_;
  /// The link pairs kept apart while closing, found at the preshape.
  std::vector<std::pair<int, int>> self_pairs_;
  /// Per link, a bounding sphere of its shapes: centre in the link frame, radius.
  std::vector<Eigen::Vector3d> link_centre_;
  std::vector<double> link_radius_m_;
};

}  // namespace vhgrasp::hand
