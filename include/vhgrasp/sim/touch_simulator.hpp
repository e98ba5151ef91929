#pragma once
/// \file
/// S2 in simulation: a spherical fingertip moved along a touch target's approach until it touches the
/// ground-truth mesh.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>

#include "vhgrasp/core/contact.hpp"
#include "vhgrasp/core/triangle_mesh.hpp"
#include "vhgrasp/exploration/touch_explorer.hpp"
#include "vhgrasp/meshing/collision_mesh.hpp"

namespace vhgrasp::sim {

/// How a simulated touch ended.
enum class TouchResult {
  kTouched,         ///< the fingertip reached the object
  kMissed,          ///< it travelled max_travel_m without touching anything
  kBlockedByTable,  ///< it would have hit the table first
  kStartsInside,    ///< the start point lies inside the object or the fingertip already touches it
};
std::string_view ToString(TouchResult result);

struct TouchOutcome {
  TouchResult result = TouchResult::kMissed;
  /// On a touch: the contact point on the true surface, its true outward normal (a real robot sensing with
  /// a wrist force-torque sensor would not know it: the explorer drops it unless told otherwise), link
  /// "fingertip".
  Contact contact;
  Eigen::Vector3d fingertip_centre = Eigen::Vector3d::Zero();  ///< where the fingertip stopped [m]
  double travel_m = 0.0;                                       ///< from the start point
  int steps = 0;                                               ///< distance queries made
};

/// Moves a sphere from target.point − start_distance_m · approach along the approach by conservative
/// advancement (each step the exact sphere–mesh distance, from FCL), so it never passes through the surface,
/// and stops within contact_tolerance_m of it. Deterministic. Immutable after construction; Touch is
/// thread-safe.
class TouchSimulator {
 public:
  struct Options {
    double fingertip_radius_m = 0.01;   ///< the probe sphere (about a fingertip)
    double start_distance_m = 0.10;     ///< start this far back from the target, along the approach
    double max_travel_m = 0.30;         ///< a miss beyond this travel
    double contact_tolerance_m = 1e-4;  ///< touching when the gap is below this
    int max_steps = 500;                ///< advancement steps before giving up (grazing approaches)
    /// The table (n, d), n up, n·p + d = 0, in the mesh's frame; the fingertip cannot go through it.
    std::optional<Eigen::Vector4d> table_plane;

    void Validate() const;
  };

  /// truth: the object's true surface in the frame the targets are given in.
  TouchSimulator(const TriangleMesh& truth, Options options);
  const Options& options() const { return options_; }

  TouchOutcome Touch(const exploration::TouchTarget& target) const;
  /// The touch as the explorer calls it: the contact (with its true normal) or nothing. The function refers
  /// to this simulator: call it only while the simulator lives.
  exploration::TouchFunction AsFunction() const;

 private:
  Options options_;
  meshing::CollisionMesh mesh_;
};

}  // namespace vhgrasp::sim
