#include "vhgrasp/hand/closer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>

#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
#include "vhgrasp/quality/force_closure.hpp"

namespace vhgrasp::hand {
namespace {

const std::filesystem::path kHands = std::filesystem::path(VHGRASP_DATA_DIR) / "hands";

TriangleMesh Box(const Eigen::Vector3d& size, const Eigen::Vector3d& c) {
  TriangleMesh m;
  m.vertices.resize(3, 8);
  for (int k = 0; k < 8; ++k) {
    m.vertices.col(k) =
        (c + (Eigen::Vector3d((k & 1), (k >> 1) & 1, (k >> 2) & 1) - Eigen::Vector3d::Constant(0.5))
                 .cwiseProduct(size))
            .cast<float>();
  }
  m.faces.resize(3, 12);
  m.faces << 0, 0, 4, 4, 0, 0, 2, 2, 0, 0, 1, 1,  //
      2, 3, 5, 7, 1, 5, 7, 6, 4, 6, 3, 7,         //
      3, 1, 7, 6, 5, 4, 3, 7, 6, 2, 7, 5;
  return m;
}

/// A closed cylinder along x, radius r, length len, centred at c, with n segments.
TriangleMesh CylinderX(double r, double len, const Eigen::Vector3d& c, int n = 64) {
  TriangleMesh m;
  m.vertices.resize(3, 2 * n + 2);
  for (int i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * i / n;
    for (int e = 0; e < 2; ++e) {
      m.vertices.col(2 * i + e) =
          (c + Eigen::Vector3d((e ? 0.5 : -0.5) * len, r * std::cos(a), r * std::sin(a))).cast<float>();
    }
  }
  m.vertices.col(2 * n) = (c - Eigen::Vector3d(0.5 * len, 0, 0)).cast<float>();
  m.vertices.col(2 * n + 1) = (c + Eigen::Vector3d(0.5 * len, 0, 0)).cast<float>();
  std::vector<Eigen::Vector3i> faces;
  for (int i = 0; i < n; ++i) {
    const int a0 = 2 * i, a1 = 2 * i + 1, b0 = 2 * ((i + 1) % n), b1 = 2 * ((i + 1) % n) + 1;
    faces.emplace_back(a0, b0, b1);  // side, outward
    faces.emplace_back(a0, b1, a1);
    faces.emplace_back(2 * n, b0, a0);      // cap at −x
    faces.emplace_back(2 * n + 1, a1, b1);  // cap at +x
  }
  m.faces.resize(3, static_cast<Eigen::Index>(faces.size()));
  for (std::size_t f = 0; f < faces.size(); ++f) m.faces.col(static_cast<Eigen::Index>(f)) = faces[f];
  return m;
}

double Lambda(const TriangleMesh& m, const Eigen::Vector3d& o) { return quality::TorqueScale(m, o); }

TEST(Closer, TestMeshesAreClosedAndOutward) {
  const TriangleMesh cyl = CylinderX(0.03, 0.2, Eigen::Vector3d::Zero());
  EXPECT_TRUE(meshing::IsWatertight(cyl));
  EXPECT_GT(meshing::SignedVolume(cyl), 0.0);
  EXPECT_GT(meshing::SignedVolume(Box(Eigen::Vector3d::Constant(0.05), Eigen::Vector3d::Zero())), 0.0);
}

TEST(Closer, ParallelJawAcrossACubeTouchesBothFacesOverTheirOverlapAndIsInForceClosure) {
  const HandModel jaw = HandModel::Load(kHands / "parallel_jaw.json");
  // A 5 cm cube whose centre is at the TCP (2 cm above the base), pads closing along y.
  const TriangleMesh cube = Box(Eigen::Vector3d::Constant(0.05), Eigen::Vector3d(0, 0, 0.025 + 0.001));
  const CollisionMesh object(cube);
  Eigen::Isometry3d tcp = Eigen::Isometry3d::Identity();
  tcp.translation() = Eigen::Vector3d(0, 0, 0.02);
  const ClosingResult r = Closer(jaw).Close(object, tcp);
  ASSERT_FALSE(r.starts_in_collision);
  // Each jaw stops 1.5 cm in (4 cm − 2.5 cm), to within the contact distance.
  EXPECT_NEAR(r.joint_values(0), 0.015, 0.001);
  EXPECT_NEAR(r.joint_values(1), 0.015, 0.001);
  std::multiset<std::string> links;
  for (const auto& c : r.contacts) {
    links.insert(c.link);
    EXPECT_NEAR(std::abs(c.point.y()), 0.025, 1e-6);
    EXPECT_NEAR(std::abs(c.normal->y()), 1.0, 1e-9);
  }
  EXPECT_GE(links.count("left_pad"), 3u);
  EXPECT_GE(links.count("right_pad"), 3u);
  const Eigen::Vector3d o(0, 0, 0.026);
  const auto fc = quality::EvaluateForceClosure(r.contacts, o, Lambda(cube, o), jaw.friction());
  EXPECT_TRUE(fc.force_closure);
  EXPECT_TRUE(fc.lp_force_closure);
  // And with point contacts (no torsion) the spread of the pad contacts alone still closes the grasp.
  FrictionModel point = jaw.friction();
  point.model = ContactModel::kPoint;
  EXPECT_TRUE(quality::EvaluateForceClosure(r.contacts, o, Lambda(cube, o), point).force_closure);
}

TEST(Closer, FiveFingerHandAroundACylinderFromTheSideTouchesWithThreeFingersAndCloses) {
  const HandModel hand = HandModel::Load(kHands / "armar6.json");
  // A 6 cm cylinder along the palm's x axis, resting against the palm (0.5 mm off, within the contact
  // distance): a power grasp, in which the palm pushes back against the fingers.
  const TriangleMesh cylinder = CylinderX(0.03, 0.2, Eigen::Vector3d(0, 0, 0.0305));
  const CollisionMesh object(cylinder);
  const ClosingResult r = Closer(hand).Close(object, Eigen::Isometry3d::Identity());
  ASSERT_FALSE(r.starts_in_collision);
  std::set<std::string> fingers;
  for (const auto& c : r.contacts) {
    if (c.link != "palm") fingers.insert(c.link.substr(0, c.link.find('_')));
    // Every contact lies on the cylinder's surface with the outward radial normal.
    const Eigen::Vector3d radial(0, c.point.y(), c.point.z() - 0.0305);
    EXPECT_NEAR(radial.norm(), 0.03, 0.0015) << c.link;
    EXPECT_GT(c.normal->dot(radial.normalized()), 0.95) << c.link;
  }
  EXPECT_GE(fingers.size(), 3u);
  const Eigen::Vector3d o(0, 0, 0.0305);
  const auto fc = quality::EvaluateForceClosure(r.contacts, o, Lambda(cylinder, o), hand.friction());
  EXPECT_TRUE(fc.force_closure);
  EXPECT_TRUE(fc.lp_force_closure);
  // Touching, not penetrating.
  const HandCollision collision(hand, object);
  EXPECT_FALSE(collision.InCollision(Eigen::Isometry3d::Identity() * hand.tcp().inverse(), r.joint_values));
  // Deterministic.
  const ClosingResult again = Closer(hand).Close(object, Eigen::Isometry3d::Identity());
  EXPECT_EQ(again.joint_values, r.joint_values);
  EXPECT_EQ(again.contacts.size(), r.contacts.size());
}

TEST(Closer, FreeAirClosesFullyWithoutContactsAndAPoseInsideStartsInCollision) {
  const HandModel hand = HandModel::Load(kHands / "armar6.json");
  const TriangleMesh cylinder = CylinderX(0.03, 0.2, Eigen::Vector3d(0, 0, 0.035));
  const CollisionMesh object(cylinder);
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(0, 0, -1.0);
  const ClosingResult air = Closer(hand).Close(object, far);
  EXPECT_FALSE(air.starts_in_collision);
  EXPECT_TRUE(air.contacts.empty());
  EXPECT_NEAR(air.joint_values.maxCoeff(), 1.6, 1e-12);
  Eigen::Isometry3d inside = Eigen::Isometry3d::Identity();
  inside.translation() = Eigen::Vector3d(0, 0, 0.035);
  const ClosingResult r = Closer(hand).Close(object, inside);
  EXPECT_TRUE(r.starts_in_collision);
  EXPECT_TRUE(r.contacts.empty());
  // Above the object but below a table plane: also a start in collision.
  const ClosingResult table = Closer(hand).Close(object, far, Eigen::Vector4d(0, 0, 1, 0.5));
  EXPECT_TRUE(table.starts_in_collision);
  Closer::Options bad;
  bad.max_step_rad = 0.05;
  EXPECT_THROW(Closer(hand, bad), InvalidArgument);
}

}  // namespace
}  // namespace vhgrasp::hand
