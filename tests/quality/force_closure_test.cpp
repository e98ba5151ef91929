#include "vhgrasp/quality/force_closure.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <numbers>

#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"

namespace vhgrasp::quality {
namespace {
using testing::ExpectThrowWith;
constexpr double kDeg = std::numbers::pi / 180.0;

Contact At(const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
  Contact c;
  c.point = p;
  c.normal = n.normalized();
  return c;
}

TEST(FrictionCone, EdgesAreUnitAndAtAtanMuFromTheInwardNormal) {
  Rng rng(2);
  for (double mu : {0.1, 0.35, 1.0, 2.5}) {
    const Eigen::Vector3d n = rng.UnitVector();
    const Eigen::Matrix3Xd cone = FrictionConeEdges(n, mu, 8);
    ASSERT_EQ(cone.cols(), 8);
    for (Eigen::Index k = 0; k < 8; ++k) {
      EXPECT_NEAR(cone.col(k).norm(), 1.0, 1e-12);
      EXPECT_NEAR(std::acos(cone.col(k).dot(-n)), std::atan(mu), 1e-12)
          << "mu " << mu;  // not 45° for every μ
    }
    // Consecutive edges are 2π/8 apart around the axis.
    const Eigen::Vector3d a = cone.col(0) + n * cone.col(0).dot(-n);
    const Eigen::Vector3d b = cone.col(1) + n * cone.col(1).dot(-n);
    EXPECT_NEAR(std::acos(a.normalized().dot(b.normalized())), std::numbers::pi / 4, 1e-12);
  }
}

/// Half-angle of the linearized 8-edge cone in direction θ around its axis (θ = 0 at an edge).
double HalfAngle(double mu, double theta) {
  const double sector = 2 * std::numbers::pi / 8;
  double t = std::fmod(theta, sector);
  if (t < 0) t += sector;
  return std::atan(mu * std::cos(sector / 2) / std::cos(t - sector / 2));
}

/// Two 4-point patches (corners of a 0.2 mm square, so the lines between them stay within 0.23° of x) on
/// opposite faces x = ±2.5 cm of a 5 cm box, their normals tilted by φ in direction d (⊥ x).
std::vector<Contact> Patches(double phi, const Eigen::Vector3d& d) {
  const Eigen::Vector3d n = std::cos(phi) * Eigen::Vector3d::UnitX() + std::sin(phi) * d;
  std::vector<Contact> contacts;
  for (double sx : {1.0, -1.0}) {
    for (double a : {-0.0001, 0.0001}) {
      for (double b : {-0.0001, 0.0001}) contacts.push_back(At(Eigen::Vector3d(0.025 * sx, a, b), sx * n));
    }
  }
  return contacts;
}

TEST(ForceClosure, OpposingPatchesCloseExactlyInsideTheLinearizedCone) {
  for (double mu : {0.2, 0.35, 0.7}) {
    for (double wanted_theta : {0.0, std::numbers::pi / 8}) {
      // The direction (in the plane ⊥ x) that sits at wanted_theta in the untilted normal's cone frame.
      const Eigen::Vector3d n0 = Eigen::Vector3d::UnitX();
      const Eigen::Vector3d t1 = n0.unitOrthogonal();
      const Eigen::Vector3d t2 = n0.cross(t1);
      // The line to the other patch deviates from the cone axis opposite to the tilt, so tilt toward θ + π.
      const Eigen::Vector3d d = -(std::cos(wanted_theta) * t1 + std::sin(wanted_theta) * t2);
      FrictionModel friction;
      friction.mu = mu;
      // Bisection on the tilt for the force-closure boundary (closed at 0°, open at 60°), both tests each
      // step.
      double lo = 0.0;
      double hi = 60.0;
      while (hi - lo > 0.05) {
        const double mid = 0.5 * (lo + hi);
        const ForceClosureResult r =
            EvaluateForceClosure(Patches(mid * kDeg, d), Eigen::Vector3d::Zero(), 1.0 / 0.03, friction);
        EXPECT_EQ(r.force_closure, r.lp_force_closure) << "mu " << mu << " phi " << mid;
        (r.force_closure ? lo : hi) = mid;
      }
      const double boundary_found = 0.5 * (lo + hi);
      // Predicted boundary: the line between the patches leaves the cone at its half-angle in that direction.
      const double predicted = HalfAngle(mu, wanted_theta) / kDeg;
      std::cout << "[ info ] mu " << mu << ", theta " << wanted_theta / kDeg << " deg: boundary "
                << boundary_found << " deg, predicted " << predicted << " deg\n";
      EXPECT_NEAR(boundary_found, predicted, 0.5) << "mu " << mu << " theta " << wanted_theta;
    }
  }
}

TEST(ForceClosure, TwoPointContactsAreNeverInForceClosure) {
  Rng rng(4);
  for (int t = 0; t < 50; ++t) {
    const double phi = rng.Uniform(0.0, 10.0) * kDeg;
    const Eigen::Vector3d d = Eigen::Vector3d(0, rng.Normal(), rng.Normal()).normalized();
    const Eigen::Vector3d n = std::cos(phi) * Eigen::Vector3d::UnitX() + std::sin(phi) * d;
    FrictionModel friction;
    friction.mu = rng.Uniform(0.1, 1.5);
    const std::vector<Contact> two = {At({0.025, 0, 0}, n), At({-0.025, 0, 0}, -n)};
    const ForceClosureResult r = EvaluateForceClosure(two, Eigen::Vector3d::Zero(), 1.0 / 0.03, friction);
    EXPECT_FALSE(r.force_closure);
    EXPECT_FALSE(r.lp_force_closure);
    EXPECT_EQ(r.epsilon, 0.0);
  }
}

TEST(ForceClosure, ContactsAroundASphereCloseAndOneFaceOrOneContactDoesNot) {
  const auto radial = [](const Eigen::Vector3d& u) { return At(0.05 * u.normalized(), u); };
  const std::vector<Contact> tetra = {radial({1, 1, 1}), radial({1, -1, -1}), radial({-1, 1, -1}),
                                      radial({-1, -1, 1})};
  std::vector<Contact> three;
  for (int k = 0; k < 3; ++k) {
    const double a = 2 * std::numbers::pi * k / 3;
    three.push_back(radial({std::cos(a), std::sin(a), 0}));
  }
  const FrictionModel friction;
  for (const auto& set : {tetra, three}) {
    const ForceClosureResult r = EvaluateForceClosure(set, Eigen::Vector3d::Zero(), 1 / 0.05, friction);
    EXPECT_TRUE(r.force_closure);
    EXPECT_TRUE(r.lp_force_closure);
    EXPECT_GT(r.epsilon, 0.0);
    EXPECT_GT(r.hull_volume, 0.0);
  }
  std::vector<Contact> one_face;
  for (double a : {-0.01, 0.01}) {
    for (double b : {-0.01, 0.01}) one_face.push_back(At({a, b, 0.02}, {0, 0, 1}));
  }
  const ForceClosureResult face = EvaluateForceClosure(one_face, Eigen::Vector3d::Zero(), 1 / 0.05, friction);
  EXPECT_FALSE(face.force_closure);
  EXPECT_FALSE(face.lp_force_closure);
  const ForceClosureResult single =
      EvaluateForceClosure({radial({0, 0, 1})}, Eigen::Vector3d::Zero(), 1 / 0.05, friction);
  EXPECT_FALSE(single.force_closure);
  EXPECT_FALSE(single.diagnostic.empty());
  const ForceClosureResult none = EvaluateForceClosure({}, Eigen::Vector3d::Zero(), 1 / 0.05, friction);
  EXPECT_FALSE(none.force_closure);
}

TEST(ForceClosure, EpsilonIsUnchangedByUniformScaling) {
  Rng rng(6);
  std::vector<Contact> contacts;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d u = rng.UnitVector();
    contacts.push_back(At(0.05 * u, u));
  }
  const Eigen::Vector3d o(0.001, -0.002, 0.003);
  const ForceClosureResult base = EvaluateForceClosure(contacts, o, 1 / 0.06, {});
  ASSERT_TRUE(base.force_closure);
  for (double s : {0.1, 3.0}) {
    std::vector<Contact> scaled = contacts;
    for (auto& c : scaled) c.point *= s;
    const ForceClosureResult r = EvaluateForceClosure(scaled, s * o, 1 / (0.06 * s), {});
    EXPECT_NEAR(r.epsilon, base.epsilon, 1e-9 * base.epsilon + 1e-12);
  }
}

TEST(ForceClosure, HullAndLinearProgramAgreeOnRandomContactSets) {
  Rng rng(10);
  int closed = 0;
  int agreed = 0;
  int total = 0;
  for (int t = 0; t < 1000; ++t) {
    std::vector<Contact> contacts;
    const int n = static_cast<int>(rng.UniformInt(1, 6));
    const int kind = static_cast<int>(rng.UniformInt(0, 3));
    for (int k = 0; k < n; ++k) {
      Eigen::Vector3d u = rng.UnitVector();
      if (kind == 1) u.z() = std::abs(u.z()) + 0.5;  // all on the upper side: often not closed
      Eigen::Vector3d normal = u.normalized();
      if (kind == 2) normal = (normal + 0.5 * rng.UnitVector()).normalized();  // noisy normals
      contacts.push_back(At(0.05 * u.normalized(), normal));
      if (kind == 3 && k == 0) contacts.push_back(contacts.back());  // an exact duplicate
    }
    FrictionModel friction;
    friction.mu = rng.Uniform(0.05, 1.2);
    const auto w = ContactWrenches(contacts, Eigen::Vector3d::Zero(), 1 / 0.05, friction);
    const HullQuality hull = HullTest(w);
    EXPECT_EQ(hull.volume, 0.0);  // not asked for
    if (total % 50 == 0) {
      // The volume changes nothing else.
      const HullQuality with_volume = HullTest(w, true);
      EXPECT_EQ(with_volume.force_closure, hull.force_closure);
      EXPECT_EQ(with_volume.epsilon, hull.epsilon);
      EXPECT_EQ(with_volume.facets, hull.facets);
      if (hull.force_closure) EXPECT_GT(with_volume.volume, 0.0);
    }
    double t_star = 0.0;
    const bool lp = LinearProgramTest(w, &t_star);
    ++total;
    closed += hull.force_closure;
    if (hull.force_closure == lp) {
      ++agreed;
    } else {
      ADD_FAILURE() << "disagreement: " << contacts.size() << " contacts, mu " << friction.mu << ", eps "
                    << hull.epsilon << ", t* " << t_star;
    }
  }
  std::cout << "[ info ] " << agreed << " of " << total << " agree; " << closed << " in force closure\n";
  EXPECT_GT(closed, 100);
  EXPECT_LT(closed, total - 100);
}

TEST(ForceClosure, SoftFingersResistTorsionSoTwoPadsClose) {
  FrictionModel soft;
  soft.model = ContactModel::kSoftFinger;
  soft.torsion_m = 0.005;
  const std::vector<Contact> two = {At({0.025, 0, 0}, {1, 0, 0}), At({-0.025, 0, 0}, {-1, 0, 0})};
  const ForceClosureResult point = EvaluateForceClosure(two, Eigen::Vector3d::Zero(), 1 / 0.03, {});
  const ForceClosureResult pads = EvaluateForceClosure(two, Eigen::Vector3d::Zero(), 1 / 0.03, soft);
  EXPECT_FALSE(point.force_closure);
  EXPECT_TRUE(pads.force_closure);
  EXPECT_TRUE(pads.lp_force_closure);
  EXPECT_EQ(pads.wrenches, 2 * 10);
}

TEST(ForceClosure, BadInputIsRejectedClearly) {
  Contact no_normal;
  no_normal.point = Eigen::Vector3d(1, 0, 0);
  ExpectThrowWith<InvalidArgument>([&] { ContactWrenches({no_normal}, Eigen::Vector3d::Zero(), 1.0, {}); },
                                   {"contact 0", "no outward normal"});
  FrictionModel f;
  f.mu = -1;
  ExpectThrowWith<InvalidArgument>([&] { f.Validate(); }, {"mu = -1", "> 0"});
  ExpectThrowWith<InvalidArgument>([] { ParseContactModel("hard"); }, {"'hard'", "soft_finger"});
  Eigen::Matrix<double, 6, Eigen::Dynamic> nan = Eigen::Matrix<double, 6, Eigen::Dynamic>::Ones(6, 10);
  nan(2, 3) = std::nan("");
  EXPECT_FALSE(HullTest(nan).force_closure);
  EXPECT_FALSE(LinearProgramTest(nan));
  // A flat set (all wrenches in a 5-D subspace) is degenerate for qhull: "not force closure", no exception.
  Eigen::Matrix<double, 6, Eigen::Dynamic> flat = Eigen::Matrix<double, 6, Eigen::Dynamic>::Random(6, 20);
  flat.row(5).setZero();
  const HullQuality h = HullTest(flat);
  EXPECT_FALSE(h.force_closure);
  EXPECT_FALSE(h.diagnostic.empty());
}

}  // namespace
}  // namespace vhgrasp::quality
