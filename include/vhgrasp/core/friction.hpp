#pragma once
/// \file
/// The contact model and friction of a hand's fingers (a value type shared by hand and quality).

#include <string_view>

namespace vhgrasp {

/// How a finger touches: a point with Coulomb friction, or a soft finger that also resists torsion about the
/// normal (rubber pads).
enum class ContactModel { kPoint, kSoftFinger };
std::string_view ToString(ContactModel model);
/// Parses "point" or "soft_finger"; throws InvalidArgument otherwise.
ContactModel ParseContactModel(std::string_view text);

struct FrictionModel {
  double mu = 0.35;    ///< Coulomb friction coefficient, > 0
  int cone_edges = 8;  ///< edges m of the linearized cone, in [3, kMaxConeEdges]
  /// More edges than this add nothing measurable to ε and multiply the wrench sets (100 000 took 1.1 GB).
  static constexpr int kMaxConeEdges = 64;
  ContactModel model = ContactModel::kPoint;
  double torsion_m =
      0.0;  ///< soft finger: torsional friction coefficient γ [m] (max torque = γ · normal force)
  void Validate() const;
};

}  // namespace vhgrasp
