#pragma once
/// \file
/// Contact: a point on an object's surface, touched by a finger or a probe (design §4).

#include <Eigen/Core>
#include <optional>
#include <string>

namespace vhgrasp {

/// One contact. The normal is the object's outward unit surface normal at the point; it is optional because a
/// real robot that infers contacts from a wrist force-torque sensor does not know it.
struct Contact {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< [m]
  std::optional<Eigen::Vector3d> normal;            ///< outward unit normal, if known
  std::string link;                                 ///< hand link that made the contact, or empty
};

}  // namespace vhgrasp
