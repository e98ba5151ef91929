#pragma once
/// \file
/// Force closure and the Ferrari–Canny ε of a set of contact wrenches, by two independent tests.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "vhgrasp/core/contact.hpp"
#include "vhgrasp/quality/wrench_space.hpp"

namespace vhgrasp::quality {

/// What the convex-hull test found.
struct HullQuality {
  bool force_closure = false;  ///< the origin lies strictly inside the hull of the wrenches
  double epsilon = 0.0;  ///< smallest distance from the origin to a hull facet (L1 ε); 0 when not closed
  double volume = 0.0;   ///< hull volume, when asked for (0 when not, or when the wrenches are degenerate)
  int facets = 0;
  std::string diagnostic;  ///< why there is no hull (degenerate or too few wrenches), else empty
};

/// Force closure by a 6-D convex hull (reentrant qhull, writes no files). Degenerate, flat or too few
/// wrenches give "not force closure" with a diagnostic, never an exception. Thread-safe. with_volume: also
/// the hull's volume (every facet's area in 6-D: on a closing's 100 wrenches it cost about as much as the
/// hull; ε and force closure do not need it).
HullQuality HullTest(const Eigen::Matrix<double, 6, Eigen::Dynamic>& wrenches, bool with_volume = false);

/// The independent test: the origin is in the interior of the wrenches' convex hull iff they span R⁶ (rank 6,
/// by SVD) and the linear program max t s.t. Σαᵢwᵢ = 0, Σαᵢ = 1, αᵢ ≥ t has t* > 0 (a
/// strictly positive combination), solved exactly by a two-phase simplex with Bland's rule (7 rows; tens of
/// microseconds where NLopt's SLSQP took milliseconds). Returns t* through optimum when given (−1 when the
/// origin is outside the hull, so the program is infeasible for t ≥ 0; t* ≥ 0 otherwise).
bool LinearProgramTest(const Eigen::Matrix<double, 6, Eigen::Dynamic>& wrenches, double* optimum = nullptr);

/// Both tests on the contacts of a grasp, about the object centre o with torque scale λ.
struct ForceClosureResult {
  bool force_closure = false;  ///< by the hull test
  bool lp_force_closure = false;
  double epsilon = 0.0;
  double hull_volume = 0.0;
  int wrenches = 0;
  std::string diagnostic;
};

ForceClosureResult EvaluateForceClosure(const std::vector<Contact>& contacts, const Eigen::Vector3d& o,
                                        double lambda, const FrictionModel& friction = {});

}  // namespace vhgrasp::quality
