#pragma once
/// \file
/// Grasp: a hand pose with its closed configuration, contacts and scores (design §2, §4).

#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

#include "vhgrasp/core/contact.hpp"

namespace vhgrasp {

/// A grasp hypothesis. pose_W is the TCP frame G in the scene frame W: z = approach direction (out of the
/// palm, toward the object), y = closing direction, x = y × z (design §2).
struct Grasp {
  Eigen::Isometry3d pose_W = Eigen::Isometry3d::Identity();
  std::string hand;                      ///< hand name, as in its description file
  std::map<std::string, double> joints;  ///< joint name → angle [rad] or position [m] after closing
  std::string planner;                   ///< "surface", "skeleton", ...
  std::string preshape = "open";         ///< the hand's preshape before closing (from the hand file)
  double quality = 0.0;                  ///< the planner's wrench-space quality ε on the estimated mesh
  double score = 0.0;                    ///< S6 score (P_G estimate in [0, 1], or the baseline's quality)
  std::vector<Contact> contacts;         ///< contacts in W after closing

  /// The approach direction (z axis of the TCP frame) in W.
  Eigen::Vector3d approach_W() const { return pose_W.linear().col(2); }
};

}  // namespace vhgrasp
