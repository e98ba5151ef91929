#include "vhgrasp/core/contact.hpp"

namespace vhgrasp {

Contact Transformed(const Contact& contact, const Eigen::Isometry3d& T) {
  Contact c = contact;
  c.point = T * contact.point;
  if (contact.normal) c.normal = T.linear() * *contact.normal;
  return c;
}

std::vector<Contact> Transformed(const std::vector<Contact>& contacts, const Eigen::Isometry3d& T) {
  std::vector<Contact> out;
  out.reserve(contacts.size());
  for (const Contact& c : contacts) out.push_back(Transformed(c, T));
  return out;
}

}  // namespace vhgrasp
