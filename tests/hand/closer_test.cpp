#include "vhgrasp/hand/closer.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <set>

#include "test_meshes.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
#include "vhgrasp/quality/force_closure.hpp"

namespace vhgrasp::hand {
namespace {

using meshing::CollisionMesh;

const std::filesystem::path kHands = std::filesystem::path(VHGRASP_DATA_DIR) / "hands";

double Lambda(const TriangleMesh& m, const Eigen::Vector3d& o) { return quality::TorqueScale(m, o); }

/// Brute-force distance between two shapes (an oracle for LinkLinkDistance that shares none of its code):
/// points sampled along a capsule's axis or over a box's volume, each measured to the other shape's core
/// (a segment or the box) in closed form. Within the sampling step of the true signed distance.
double SampledShapeDistance(const Shape& a, const Eigen::Isometry3d& T_a, const Shape& b,
                            const Eigen::Isometry3d& T_b) {
  const auto core_distance = [&](const Eigen::Vector3d& p) {
    if (b.type == Shape::Type::kBox) {
      const Eigen::Vector3d local = T_b.inverse() * p;
      const Eigen::Vector3d excess = local.cwiseAbs() - 0.5 * b.size;
      const double outside = excess.cwiseMax(0.0).norm();
      return outside > 0.0 ? outside : excess.maxCoeff();
    }
    const double half = b.type == Shape::Type::kCapsule ? 0.5 * b.length_m : 0.0;
    const Eigen::Vector3d q0 = T_b * Eigen::Vector3d(0, 0, -half), q1 = T_b * Eigen::Vector3d(0, 0, half);
    const Eigen::Vector3d d = q1 - q0;
    const double t = d.squaredNorm() > 0.0 ? std::clamp((p - q0).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    return (p - (q0 + t * d)).norm() - b.radius_m;
  };
  double nearest = std::numeric_limits<double>::infinity();
  constexpr int kSamples = 41;
  if (a.type == Shape::Type::kBox) {
    for (int i = 0; i < kSamples; ++i) {
      for (int j = 0; j < kSamples; ++j) {
        for (int k = 0; k < kSamples; ++k) {
          const Eigen::Vector3d u(i, j, k);
          const Eigen::Vector3d local =
              (u / (kSamples - 1) - Eigen::Vector3d::Constant(0.5)).cwiseProduct(a.size);
          nearest = std::min(nearest, core_distance(T_a * local));
        }
      }
    }
    return nearest;
  }
  const double half = a.type == Shape::Type::kCapsule ? 0.5 * a.length_m : 0.0;
  for (int i = 0; i < 20 * kSamples; ++i) {
    const double z = (static_cast<double>(i) / (20 * kSamples - 1) - 0.5) * 2.0 * half;
    nearest = std::min(nearest, core_distance(T_a * Eigen::Vector3d(0, 0, z)));
  }
  return nearest - a.radius_m;
}

/// The smallest sampled distance between links of different chains that SelfCollisionPairs would check,
/// found from the hand's description alone.
double SampledSelfDistance(const HandModel& hand, const Eigen::VectorXd& start, const Eigen::VectorXd& q) {
  const auto start_poses = hand.LinkPoses(start);
  const auto poses = hand.LinkPoses(q);
  double nearest = std::numeric_limits<double>::infinity();
  const auto& links = hand.links();
  for (std::size_t a = 0; a < links.size(); ++a) {
    for (std::size_t b = a + 1; b < links.size(); ++b) {
      if (links[a].shapes.size() != 1 || links[b].shapes.size() != 1) continue;
      const auto ca = hand.JointChain(static_cast<int>(a)), cb = hand.JointChain(static_cast<int>(b));
      bool related = false;
      for (int j : ca) related = related || std::find(cb.begin(), cb.end(), j) != cb.end();
      for (const Joint& j : hand.joints()) {
        related = related || (j.parent == static_cast<int>(std::min(a, b)) &&
                              j.child == static_cast<int>(std::max(a, b)));
      }
      if (related) continue;
      const Shape& sa = links[a].shapes[0];
      const Shape& sb = links[b].shapes[0];
      if (SampledShapeDistance(sa, start_poses[a] * sa.pose, sb, start_poses[b] * sb.pose) < 0.001) continue;
      nearest = std::min(nearest, SampledShapeDistance(sa, poses[a] * sa.pose, sb, poses[b] * sb.pose));
    }
  }
  return nearest;
}

TEST(Closer, TestMeshesAreClosedAndOutward) {
  const TriangleMesh cyl = testing::CylinderMeshX(0.03, 0.2, Eigen::Vector3d::Zero());
  EXPECT_TRUE(meshing::IsWatertight(cyl));
  EXPECT_GT(meshing::SignedVolume(cyl), 0.0);
  EXPECT_GT(meshing::SignedVolume(testing::BoxMesh(Eigen::Vector3d::Constant(0.05), Eigen::Vector3d::Zero())),
            0.0);
}

TEST(Closer, ParallelJawAcrossACubeTouchesBothFacesOverTheirOverlapAndIsInForceClosure) {
  const HandModel jaw = HandModel::Load(kHands / "parallel_jaw.json");
  // A 5 cm cube whose centre is at the TCP (2 cm above the base), pads closing along y.
  const TriangleMesh cube =
      testing::BoxMesh(Eigen::Vector3d::Constant(0.05), Eigen::Vector3d(0, 0, 0.025 + 0.001));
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
  const TriangleMesh cylinder = testing::CylinderMeshX(0.03, 0.2, Eigen::Vector3d(0, 0, 0.0305));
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

TEST(Closer, TheActuatorsCloseTogetherSoTheirOrderInTheFileDoesNotMatter) {
  // The five-finger hand with its two actuators listed in the other order: every closing ends in the same
  // joint values (all actuators advance at once), also where the wrist's lift couples the chains (a top grasp
  // on a lying cylinder whose fingertips press the table), and the lift is the same.
  const std::string text = testing::ReadText(kHands / "armar6.json");
  nlohmann::json swapped = nlohmann::json::parse(text);
  std::swap(swapped["actuators"][0], swapped["actuators"][1]);
  const HandModel hand = HandModel::Parse(text, "armar6.json");
  const HandModel other = HandModel::Parse(swapped.dump(), "swapped.json");
  ASSERT_EQ(other.actuators()[0].name, "thumb");
  const TriangleMesh side = testing::CylinderMeshX(0.03, 0.2, Eigen::Vector3d(0, 0, 0.0305));
  const TriangleMesh low = testing::CylinderMeshX(0.025, 0.15, Eigen::Vector3d(0, 0, 0.025));
  Eigen::Isometry3d top = Eigen::Isometry3d::Identity();
  top.linear() = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  top.translation() = Eigen::Vector3d(0, 0, 0.1);
  struct Case {
    const TriangleMesh* mesh;
    Eigen::Isometry3d T;
    std::optional<Eigen::Vector4d> table;
    std::string preshape;
  };
  int lifted = 0;
  for (const Case& c : {Case{&side, Eigen::Isometry3d::Identity(), std::nullopt, "open"},
                        Case{&low, top, Eigen::Vector4d(0, 0, 1, 0), "precision"},
                        Case{&low, top, Eigen::Vector4d(0, 0, 1, 0), "power"}}) {
    Closer::Options o;
    o.preshape = c.preshape;
    const CollisionMesh object(*c.mesh);
    // Lower the top grasp until the fingertips reach the table, as the guarded approach would.
    Eigen::Isometry3d T = c.T;
    if (c.table) {
      while (
          !HandBelowPlane(hand, *c.table,
                          T * Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.001)) * hand.tcp().inverse(),
                          hand.JointValues(hand.Preshape(c.preshape))) &&
          !HandCollision(hand, object)
               .InCollision(T * Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.001)) * hand.tcp().inverse(),
                            hand.JointValues(hand.Preshape(c.preshape)))) {
        T = T * Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.001));
      }
    }
    const ClosingResult a = Closer(hand, o).Close(object, T, c.table);
    const ClosingResult b = Closer(other, o).Close(object, T, c.table);
    ASSERT_FALSE(a.starts_in_collision);
    EXPECT_LT((a.joint_values - b.joint_values).cwiseAbs().maxCoeff(), 1e-12) << c.preshape;
    EXPECT_NEAR(a.wrist_lift_m, b.wrist_lift_m, 1e-12) << c.preshape;
    EXPECT_EQ(a.contacts.size(), b.contacts.size()) << c.preshape;
    lifted += a.wrist_lift_m > 0.001;
  }
  EXPECT_GE(lifted, 1);  // the case the order could change
}

TEST(Closer, FreeAirClosesFullyWithoutContactsAndAPoseInsideStartsInCollision) {
  const HandModel hand = HandModel::Load(kHands / "armar6.json");
  const TriangleMesh cylinder = testing::CylinderMeshX(0.03, 0.2, Eigen::Vector3d(0, 0, 0.035));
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
  bad.max_step_rad = 1.5;
  EXPECT_THROW(Closer(hand, bad), InvalidArgument);
  Closer::Options loose;
  loose.far_relative_error = -0.5;
  testing::ExpectThrowWith<InvalidArgument>([&] { Closer(hand, loose); }, {"far_relative_error", "-0.5"});
  Closer::Options nan_far;
  nan_far.far_distance_m = std::numeric_limits<double>::quiet_NaN();
  testing::ExpectThrowWith<InvalidArgument>([&] { Closer(hand, nan_far); }, {"far_distance_m"});
}

TEST(Closer, LinkLinkDistanceMatchesSampledShapesForEveryShapePair) {
  // Capsule–capsule (closed form), and box–capsule, box–box, sphere–box (FCL) against the sampled oracle,
  // apart and interpenetrating, over random poses.
  Shape capsule;
  capsule.type = Shape::Type::kCapsule;
  capsule.radius_m = 0.009;
  capsule.length_m = 0.036;
  Shape box;
  box.type = Shape::Type::kBox;
  box.size = Eigen::Vector3d(0.09, 0.05, 0.03);
  Shape sphere;
  sphere.type = Shape::Type::kSphere;
  sphere.radius_m = 0.012;
  const std::vector<std::pair<Shape, Shape>> pairs = {{capsule, capsule}, {box, capsule}, {capsule, box},
                                                      {box, box},         {sphere, box},  {sphere, capsule}};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> position(-0.06, 0.06);
  int apart = 0, meeting = 0;
  for (const auto& [sa, sb] : pairs) {
    for (int i = 0; i < 25; ++i) {
      Eigen::Isometry3d T_a = Eigen::Isometry3d::Identity(), T_b = Eigen::Isometry3d::Identity();
      T_b.translation() = Eigen::Vector3d(position(rng), position(rng), position(rng));
      T_b.linear() = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
      Link la{"a", {sa}, false};
      Link lb{"b", {sb}, false};
      const double d = LinkLinkDistance(la, T_a, lb, T_b);
      const double oracle = SampledShapeDistance(sa, T_a, sb, T_b);
      // The oracle samples one shape, so it is never below the truth and at most a sampling step above.
      const double step = sa.type == Shape::Type::kBox ? 0.5 * sa.size.norm() / 40 : 0.001;
      if (oracle > step) {
        EXPECT_NEAR(d, oracle, step) << "pair " << static_cast<int>(sa.type) << "/"
                                     << static_cast<int>(sb.type);
        ++apart;
      } else if (oracle < -step) {
        EXPECT_LT(d, 0.0);
        ++meeting;
      }
    }
  }
  EXPECT_GE(apart, 40);
  EXPECT_GE(meeting, 20);
  // Capsules: the penetration depth exactly (parallel axes 1 cm apart, radii 9 mm: −8 mm).
  Eigen::Isometry3d T_b = Eigen::Isometry3d::Identity();
  T_b.translation() = Eigen::Vector3d(0.01, 0, 0);
  EXPECT_NEAR(
      LinkLinkDistance({"a", {capsule}, false}, Eigen::Isometry3d::Identity(), {"b", {capsule}, false}, T_b),
      -0.008, 1e-12);
}

TEST(Closer, SelfCollisionPairsAreTheIndependentLinksThatStartApart) {
  const HandModel hand = HandModel::Load(kHands / "armar6.json");
  const auto pairs = SelfCollisionPairs(hand, hand.JointValues(hand.Preshape("open")), 0.001);
  std::set<std::pair<std::string, std::string>> names;
  for (const auto& [a, b] : pairs) names.insert({hand.links()[a].name, hand.links()[b].name});
  // Five chains of two links: 10 · 8 / 2 = 40 finger–finger and thumb–finger pairs, plus the five distal
  // links against the palm (a proximal phalanx is the palm's child: not checked).
  EXPECT_EQ(pairs.size(), 45u);
  EXPECT_TRUE(names.count({"index_distal", "thumb_distal"}));
  EXPECT_TRUE(names.count({"index_proximal", "middle_proximal"}));
  EXPECT_TRUE(names.count({"palm", "thumb_distal"}));
  EXPECT_FALSE(names.count({"palm", "index_proximal"}));
  EXPECT_FALSE(names.count({"index_proximal", "index_distal"}));
  // The jaw: its pads, not a pad and the base it slides on.
  const HandModel jaw = HandModel::Load(kHands / "parallel_jaw.json");
  const auto jaw_pairs = SelfCollisionPairs(jaw, jaw.JointValues(jaw.Preshape("open")), 0.001);
  ASSERT_EQ(jaw_pairs.size(), 1u);
  EXPECT_EQ(jaw.links()[jaw_pairs[0].first].name, "left_pad");
  EXPECT_EQ(jaw.links()[jaw_pairs[0].second].name, "right_pad");
}

TEST(Closer, NoClosingEndsWithLinksOfDifferentChainsInterpenetrating) {
  // Cylinders of 1–8 cm along and across the hand, boxes, free air; both hands, every preshape, a few
  // offsets. The distance at the end is checked against the sampled oracle, not the closer's own numbers.
  std::vector<TriangleMesh> objects;
  for (double d : {0.01, 0.02, 0.04, 0.06, 0.08}) {
    objects.push_back(testing::CylinderMeshX(0.5 * d, 0.2, Eigen::Vector3d(0, 0, 0.5 * d + 0.004)));
  }
  for (double side : {0.02, 0.05, 0.08}) {
    objects.push_back(testing::BoxMesh({0.03, side, 0.06}, Eigen::Vector3d(0, 0, 0.034)));
  }
  objects.push_back(testing::BoxMesh({0.01, 0.01, 0.01}, Eigen::Vector3d(0, 0, -1.0)));  // air
  int blocked = 0, closings = 0;
  for (const char* file : {"armar6.json", "parallel_jaw.json"}) {
    const HandModel hand = HandModel::Load(kHands / file);
    for (const auto& [preshape, values] : hand.preshapes()) {
      Closer::Options options;
      options.preshape = preshape;
      const Closer closer(hand, options);
      const Eigen::VectorXd start = hand.JointValues(values);
      for (const TriangleMesh& mesh : objects) {
        const CollisionMesh object(mesh);
        for (int pose = 0; pose < 4; ++pose) {
          Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
          T.linear() =
              Eigen::AngleAxisd(pose * std::numbers::pi / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
          T.translation() = Eigen::Vector3d(0.0, 0.006 * (pose - 1.5), 0.0);
          const ClosingResult r = closer.Close(object, T);
          if (r.starts_in_collision) continue;
          ++closings;
          const double oracle = SampledSelfDistance(hand, start, r.joint_values);
          EXPECT_GT(oracle, 0.0) << file << " " << preshape << " pose " << pose;
          EXPECT_GE(r.self_distance_m, 0.0005 - 1e-9);
          if (std::isfinite(oracle)) {
            EXPECT_NEAR(r.self_distance_m, oracle, 0.0005);
          }
          blocked += r.self_distance_m <= 0.001 + 1e-9 ? 1 : 0;
        }
      }
    }
  }
  EXPECT_GE(closings, 60);
  // The check is not idle: in some closings a chain was stopped by another (the jaw's pads in free air
  // stop short of each other; without the check they end touching). The five-finger hand's thumb never
  // reaches its fingers (8.8 mm at the closest on a 0.2 rad grid over all ten joints); AThumbLongEnough...
  // below is the case of a hand whose thumb does.
  EXPECT_GE(blocked, 4);
}

TEST(Closer, AThumbLongEnoughToSweepThroughAFingerStopsOnIt) {
  // A finger and an opposed thumb in one plane, the thumb long enough to sweep over the palm: the finger's
  // actuator closes first (in air, standing up), then the thumb's swings into it. Without the self-collision
  // check the thumb ends 15 mm deep in the finger (the sampled oracle at full closure).
  const auto capsule = [](double y, double length, double roll) {
    return R"({"type": "capsule", "radius_m": 0.009, "length_m": )" + std::to_string(length) +
           R"(, "pose": {"xyz": [0, )" + std::to_string(y) + R"(, 0.009], "rpy": [)" + std::to_string(roll) +
           ", 0, 0]}}";
  };
  const std::string finger = capsule(0.025, 0.032, -std::numbers::pi / 2);
  const std::string thumb = capsule(-0.03, 0.042, std::numbers::pi / 2);
  const HandModel hand = HandModel::Parse(
      R"({"format": "vhgrasp.hand/1", "name": "crossing",
      "links": [{"name": "palm", "shapes": [{"type": "box", "size": [0.04, 0.1, 0.02], "pose": {"xyz": [0, 0, -0.01]}}]},
                {"name": "finger_proximal", "shapes": [)" +
          finger + R"(]},
                {"name": "finger_distal", "shapes": [)" +
          finger + R"(]},
                {"name": "thumb_proximal", "shapes": [)" +
          thumb + R"(]},
                {"name": "thumb_distal", "shapes": [)" +
          thumb + R"(]}],
      "joints": [
        {"name": "f1", "parent": "palm", "child": "finger_proximal", "origin": {"xyz": [0, 0.05, 0]}, "axis": [1, 0, 0], "limits": [0, 1.57]},
        {"name": "f2", "parent": "finger_proximal", "child": "finger_distal", "origin": {"xyz": [0, 0.05, 0]}, "axis": [1, 0, 0], "limits": [0, 0.5]},
        {"name": "t1", "parent": "palm", "child": "thumb_proximal", "origin": {"xyz": [0, -0.05, 0]}, "axis": [-1, 0, 0], "limits": [0, 2.8]},
        {"name": "t2", "parent": "thumb_proximal", "child": "thumb_distal", "origin": {"xyz": [0, -0.06, 0]}, "axis": [-1, 0, 0], "limits": [0, 0.5]}],
      "actuators": [{"name": "finger", "joints": {"f1": 1.0, "f2": 1.0}, "closed": 1.57},
                    {"name": "thumb", "joints": {"t1": 1.0, "t2": 1.0}, "closed": 2.8}],
      "tcp": {"xyz": [0, 0, 0.05]}, "preshapes": {"open": {"finger": 0, "thumb": 0}}, "friction": {"mu": 0.5}})",
      "crossing.json");
  const Eigen::VectorXd start = hand.JointValues(hand.Preshape("open"));
  ASSERT_LT(SampledSelfDistance(hand, start, hand.JointValues({1.57, 2.8})), -0.01);  // it can cross itself
  const CollisionMesh air(testing::BoxMesh({0.01, 0.01, 0.01}, Eigen::Vector3d(0, 0, -1.0)));
  const ClosingResult r = Closer(hand).Close(air, Eigen::Isometry3d::Identity());
  ASSERT_FALSE(r.starts_in_collision);
  EXPECT_TRUE(r.contacts.empty());  // a touch of the hand itself is no contact
  // The finger closed fully; the thumb stopped on it (it first comes within 1 mm at about 1.85 rad),
  // between half the contact distance and all of it away.
  EXPECT_NEAR(r.actuator_values[0], 1.57, 1e-12);
  EXPECT_GT(r.actuator_values[1], 1.6);
  EXPECT_LT(r.actuator_values[1], 2.1);
  const double oracle = SampledSelfDistance(hand, start, r.joint_values);
  EXPECT_GT(oracle, 0.0004);
  EXPECT_LT(oracle, 0.0011);
  EXPECT_NEAR(r.self_distance_m, oracle, 0.0001);
}

TEST(Closer, AContactAtABoxEdgeHasANormalBetweenTheTwoFaces) {
  // A fingertip (a 5 mm sphere on a prismatic joint) moving diagonally onto the edge of a 4 cm cube where its
  // −x and +z faces meet. The nearest face's normal would be one of (−1, 0, 0) and (0, 0, 1), 45° off; the
  // contact's normal is the direction from the edge to the fingertip's centre, between the two.
  const HandModel hand = HandModel::Parse(
      R"({"format": "vhgrasp.hand/1", "name": "fingertip",
      "links": [{"name": "base"}, {"name": "tip", "shapes": [{"type": "sphere", "radius_m": 0.005}]}],
      "joints": [{"name": "slide", "type": "prismatic", "parent": "base", "child": "tip",
                  "axis": [0.7071067811865476, 0, -0.7071067811865476], "limits": [0, 0.08]}],
      "actuators": [{"name": "a", "joints": {"slide": 1.0}, "closed": 0.08}],
      "tcp": {"xyz": [0, 0, 0]}, "preshapes": {"open": {"a": 0}}, "friction": {"mu": 0.5}})",
      "fingertip.json");
  const CollisionMesh cube(testing::BoxMesh(Eigen::Vector3d::Constant(0.04)));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  // Start 3 cm out along the diagonal of the edge at (−0.02, y, 0.02), a little off its middle in y. (This
  // test found FCL's sphere–triangle test giving the sphere's point in its own frame: the normal was −x.)
  T.translation() = Eigen::Vector3d(-0.02, 0.004, 0.02) + 0.03 * Eigen::Vector3d(-1, 0, 1).normalized();
  const ClosingResult r = Closer(hand).Close(cube, T);
  ASSERT_FALSE(r.starts_in_collision);
  ASSERT_EQ(r.contacts.size(), 1u);
  const Contact& c = r.contacts[0];
  EXPECT_NEAR(c.point.x(), -0.02, 1e-6);
  EXPECT_NEAR(c.point.z(), 0.02, 1e-6);
  ASSERT_TRUE(c.normal.has_value());
  const Eigen::Vector3d bisector = Eigen::Vector3d(-1, 0, 1).normalized();
  EXPECT_GT(c.normal->dot(bisector), 0.999);
  EXPECT_LT(c.normal->dot(Eigen::Vector3d(-1, 0, 0)), 0.8);
  EXPECT_LT(c.normal->dot(Eigen::Vector3d(0, 0, 1)), 0.8);
  // Off the diagonal (moving along −x onto the −x face just below the edge), the face's own normal.
  const HandModel straight = HandModel::Parse(
      R"({"format": "vhgrasp.hand/1", "name": "fingertip",
      "links": [{"name": "base"}, {"name": "tip", "shapes": [{"type": "sphere", "radius_m": 0.005}]}],
      "joints": [{"name": "slide", "type": "prismatic", "parent": "base", "child": "tip",
                  "axis": [1, 0, 0], "limits": [0, 0.08]}],
      "actuators": [{"name": "a", "joints": {"slide": 1.0}, "closed": 0.08}],
      "tcp": {"xyz": [0, 0, 0]}, "preshapes": {"open": {"a": 0}}, "friction": {"mu": 0.5}})",
      "straight.json");
  T.translation() = Eigen::Vector3d(-0.05, 0.004, 0.015);
  const ClosingResult face = Closer(straight).Close(cube, T);
  ASSERT_EQ(face.contacts.size(), 1u);
  EXPECT_GT(face.contacts[0].normal->dot(Eigen::Vector3d(-1, 0, 0)), 0.999999);
}

TEST(Closer, LooseBoundsForFarLinksCloseLikeExactQueries) {
  // The fast path (far links queried for a bound within a factor) against every query exact, on poses around
  // a cylinder: the same links touch, every joint within the contact resolution, the same force closure.
  const HandModel hand = HandModel::Load(kHands / "armar6.json");
  const TriangleMesh cylinder = testing::CylinderMeshX(0.03, 0.2, Eigen::Vector3d(0, 0, 0.0305), 128);
  const CollisionMesh object(cylinder);
  Closer::Options exact_options;
  exact_options.far_relative_error = 0.0;
  const Closer fast(hand);
  const Closer exact(hand, exact_options);
  const Eigen::Vector3d o(0, 0, 0.0305);
  int closed = 0;
  for (int i = 0; i < 12; ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(0.05 * (i % 4 - 1.5), Eigen::Vector3d::UnitY()).toRotationMatrix() *
                 Eigen::AngleAxisd(0.04 * (i / 4 - 1), Eigen::Vector3d::UnitX()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(0.004 * (i % 3 - 1), 0.003 * (i % 5 - 2), -0.005 - 0.002 * (i % 2));
    const ClosingResult a = fast.Close(object, T);
    const ClosingResult b = exact.Close(object, T);
    ASSERT_EQ(a.starts_in_collision, b.starts_in_collision) << "pose " << i;
    if (a.starts_in_collision) continue;
    // A link stops between half the contact distance and all of it: 1 mm at ≥ 4.5 cm from the knuckle is
    // 0.022 rad at most.
    EXPECT_LE((a.joint_values - b.joint_values).cwiseAbs().maxCoeff(), 0.025) << "pose " << i;
    std::set<std::string> la, lb;
    for (const auto& c : a.contacts) la.insert(c.link);
    for (const auto& c : b.contacts) lb.insert(c.link);
    EXPECT_EQ(la, lb) << "pose " << i;
    EXPECT_LT(a.distance_queries, 2 * b.distance_queries);
    const auto fa = quality::EvaluateForceClosure(a.contacts, o, Lambda(cylinder, o), hand.friction());
    const auto fb = quality::EvaluateForceClosure(b.contacts, o, Lambda(cylinder, o), hand.friction());
    EXPECT_EQ(fa.force_closure, fb.force_closure) << "pose " << i;
    ++closed;
  }
  EXPECT_GE(closed, 8);
}

}  // namespace
}  // namespace vhgrasp::hand
