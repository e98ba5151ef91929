#include "vhgrasp/core/friction.hpp"

#include <cmath>
#include <string>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp {

std::string_view ToString(ContactModel model) {
  switch (model) {
    case ContactModel::kPoint:
      return "point";
    case ContactModel::kSoftFinger:
      return "soft_finger";
  }
  return "unknown";
}

ContactModel ParseContactModel(std::string_view text) {
  if (text == "point") return ContactModel::kPoint;
  if (text == "soft_finger") return ContactModel::kSoftFinger;
  throw InvalidArgument("contact model '" + std::string(text) + "': expected 'point' or 'soft_finger'");
}

void FrictionModel::Validate() const {
  if (!(mu > 0.0) || !std::isfinite(mu))
    throw InvalidArgument("FrictionModel::mu = " + FormatValue(mu) + "; must be > 0");
  if (cone_edges < 3 || cone_edges > kMaxConeEdges) {
    throw InvalidArgument("FrictionModel::cone_edges = " + std::to_string(cone_edges) + "; must be in [3, " +
                          std::to_string(kMaxConeEdges) + "]");
  }
  if (!(torsion_m >= 0.0) || !std::isfinite(torsion_m)) {
    throw InvalidArgument("FrictionModel::torsion_m = " + FormatValue(torsion_m) + "; must be >= 0");
  }
}

}  // namespace vhgrasp
