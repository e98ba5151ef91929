#pragma once
/// \file
/// S5: drops grasps the robot cannot execute — the hand would hit the table, or the approach comes from
/// under the table or from outside the arm's reach (design §1).

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "vhgrasp/core/grasp.hpp"
#include "vhgrasp/hand/hand_model.hpp"

namespace vhgrasp::planning {

struct FilterResult {
  std::vector<Grasp> kept;                     ///< in input order
  std::map<std::string, int> kept_by_planner;  ///< kept grasps per Grasp::planner
  int table_collisions =
      0;               ///< the hand (closed at the pose, or open along the approach) reaches into the table
  int from_below = 0;  ///< the approach points up by more than max_approach_elevation_deg
  int outside_reach = 0;  ///< the approach lies outside the reachability cone
  int dropped() const { return table_collisions + from_below + outside_reach; }
  std::string Report() const;
};

/// The table is the plane z = 0 of the scene frame W (S1 puts it there), the hand must stay above it. A grasp
/// is dropped, first reason first: (1) its approach points up from under the table (elevation above the
/// horizontal beyond max_approach_elevation_deg); (2) its approach is farther than reach_cone_deg from
/// reach_axis_W; (3) its hand reaches below z = table_clearance_m closed at the pose, or open (its preshape)
/// anywhere along the last approach_check_m of the approach, sampled every approach_step_m. Const and
/// thread-safe.
class GeometricFilter {
 public:
  struct Options {
    /// The length of approach before the pose that must be free of the table [m].
    double approach_check_m = 0.10;
    double approach_step_m = 0.005;
    /// The hand must stay this high above the table plane [m].
    double table_clearance_m = 0.0;
    /// The steepest upward approach allowed, above the horizontal [deg]; 0 allows horizontal ones.
    double max_approach_elevation_deg = 10.0;
    /// Reachability cone in W: approach directions within reach_cone_deg of reach_axis_W are kept; 180
    /// disables it. The default axis points away from the robot (W's x runs from the sensor to the object)
    /// and 45° down: top and front grasps are in, grasps approaching toward the robot are out.
    Eigen::Vector3d reach_axis_W = Eigen::Vector3d(1.0, 0.0, -1.0);
    double reach_cone_deg = 100.0;
    void Validate() const;
    /// Limit (1): the approach (unit, in W) points up by more than max_approach_elevation_deg.
    bool FromBelow(const Eigen::Vector3d& approach_W) const;
    /// Limit (2): the approach lies inside the reach cone.
    bool InsideReachCone(const Eigen::Vector3d& approach_W) const;
    /// Both: not from below and inside the cone (what the planners sample from).
    bool Reachable(const Eigen::Vector3d& approach_W) const {
      return !FromBelow(approach_W) && InsideReachCone(approach_W);
    }
  };

  GeometricFilter(const hand::HandModel& hand, Options options);
  const Options& options() const { return options_; }

  /// grasps: in W, each with its preshape and closed joints (as the planners return them).
  FilterResult Run(const std::vector<Grasp>& grasps) const;

 private:
  const hand::HandModel& hand_;
  Options options_;
};

/// The closed joint values of a grasp (its `joints` map) as a vector in the hand's joint order; joints the
/// map lacks take their preshape's value. Throws InvalidArgument for a joint name the hand does not have.
Eigen::VectorXd GraspJointValues(const hand::HandModel& hand, const Grasp& grasp);

}  // namespace vhgrasp::planning
