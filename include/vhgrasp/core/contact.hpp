#pragma once
/// \file
/// Contact: a point on an object's surface, touched by a finger or a probe (design §4).

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

namespace vhgrasp {

/// One contact. The normal is the object's outward unit surface normal at the point; it is optional because a
/// real robot that infers contacts from a wrist force-torque sensor does not know it.
struct Contact {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< [m]
  std::optional<Eigen::Vector3d> normal;            ///< outward unit normal, if known
  std::string link;                                 ///< hand link that made the contact, or empty
};

/// T · contact: the point moved, the normal (if any) rotated; the link kept.
Contact Transformed(const Contact& contact, const Eigen::Isometry3d& T);
/// T · every contact, in order.
std::vector<Contact> Transformed(const std::vector<Contact>& contacts, const Eigen::Isometry3d& T);

}  // namespace vhgrasp
