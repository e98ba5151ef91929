#include "vhgrasp/hand/hand_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"

namespace vhgrasp::hand {
namespace {
using testing::ExpectThrowWith;

const std::filesystem::path kHands = std::filesystem::path(VHGRASP_DATA_DIR) / "hands";

TEST(HandModel, ShippedHandsLoadAndDescribeThemselves) {
  const HandModel armar = HandModel::Load(kHands / "armar6.json");
  EXPECT_EQ(armar.name(), "armar6");
  EXPECT_EQ(armar.links().size(), 11u);
  EXPECT_EQ(armar.joints().size(), 10u);
  ASSERT_EQ(armar.actuators().size(), 2u);
  EXPECT_EQ(armar.actuators()[0].joints.size(), 8u);  // one motor, four two-joint fingers
  EXPECT_EQ(armar.friction().model, ContactModel::kPoint);
  EXPECT_DOUBLE_EQ(armar.friction().mu, 0.5);
  EXPECT_TRUE(armar.preshapes().count("power"));
  EXPECT_DOUBLE_EQ(armar.wrist_lift_m(), 0.03);
  const HandModel jaw = HandModel::Load(kHands / "parallel_jaw.json");
  EXPECT_EQ(jaw.friction().model, ContactModel::kSoftFinger);
  EXPECT_TRUE(jaw.links()[1].is_pad);
  EXPECT_EQ(jaw.joints()[0].type, Joint::Type::kPrismatic);
}

TEST(HandModel, TheJawsOpenAsWideAsTheirApertureSaysAndCloseToNothing) {
  // The pads' link frames sit on their inner faces (each pad's box lies outward of its frame): the gap is the
  // difference of the frames' y. parallel_jaw_wide is parallel_jaw's pads and contacts on a 14 cm stroke.
  for (const auto& [file, stroke_m] :
       {std::pair{"parallel_jaw.json", 0.08}, {"parallel_jaw_wide.json", 0.14}}) {
    const HandModel jaw = HandModel::Load(kHands / file);
    const auto gap = [&](const std::vector<double>& actuators) {
      const auto poses = jaw.LinkPoses(jaw.JointValues(actuators));
      return poses[2].translation().y() - poses[1].translation().y();
    };
    EXPECT_NEAR(gap(jaw.Preshape("open")), stroke_m, 1e-12) << file;
    EXPECT_DOUBLE_EQ(jaw.aperture_m(), stroke_m) << file;
    EXPECT_NEAR(gap({jaw.actuators()[0].closed}), 0.0, 1e-12) << file;
    EXPECT_NEAR(gap({0.01}), stroke_m - 0.02, 1e-12) << file;
    EXPECT_EQ(jaw.friction().model, ContactModel::kSoftFinger) << file;
    EXPECT_TRUE(jaw.links()[1].is_pad && jaw.links()[2].is_pad) << file;
    // The base spans both pads, open: nothing of a pad sticks out beyond it.
    const TriangleMesh open = jaw.GeometryMesh(jaw.JointValues(jaw.Preshape("open")), 16);
    EXPECT_NEAR(open.vertices.row(1).cwiseAbs().maxCoeff(), 0.5 * stroke_m + 0.02, 1e-6) << file;
  }
}

TEST(HandModel, ForwardKinematicsOfTheFingersMatchesTheGeometry) {
  const HandModel h = HandModel::Load(kHands / "armar6.json");
  const int distal = h.LinkIndex("index_distal");
  ASSERT_GE(distal, 0);
  // Open: the index finger (x = -3.38 cm) lies straight along +y from the palm edge (y = 5 cm): its distal
  // joint at 9.5 cm.
  auto poses = h.LinkPoses(h.JointValues(h.Preshape("open")));
  EXPECT_TRUE(poses[static_cast<std::size_t>(distal)].translation().isApprox(
      Eigen::Vector3d(-0.0338, 0.095, 0), 1e-12));
  // Both finger joints at π/2 (within the 1.6 rad limit): the proximal phalanx points along +z
  // and the distal one back along −y.
  poses = h.LinkPoses(h.JointValues({std::numbers::pi / 2, 0.0}));
  const Eigen::Isometry3d& d = poses[static_cast<std::size_t>(distal)];
  EXPECT_TRUE(d.translation().isApprox(Eigen::Vector3d(-0.0338, 0.05, 0.045), 1e-12));
  EXPECT_TRUE((d.linear() * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitY(), 1e-12));
  // The thumb, on its own actuator, did not move.
  const int thumb = h.LinkIndex("thumb_distal");
  EXPECT_TRUE(
      poses[static_cast<std::size_t>(thumb)].translation().isApprox(Eigen::Vector3d(0, -0.085, 0), 1e-12));
}

TEST(HandModel, CouplingClampsEachJointToItsLimits) {
  const HandModel jaw = HandModel::Load(kHands / "parallel_jaw.json");
  const Eigen::VectorXd q = jaw.JointValues({0.1});  // beyond the 4 cm travel
  EXPECT_DOUBLE_EQ(q(0), 0.04);
  EXPECT_DOUBLE_EQ(q(1), 0.04);
  const auto poses = jaw.LinkPoses(jaw.JointValues({0.01}));
  // Each jaw moved 1 cm inward: the inner faces are 6 cm apart.
  EXPECT_NEAR(poses[2].translation().y() - poses[1].translation().y(), 0.06, 1e-12);
  EXPECT_EQ(jaw.JointChain(2), (std::vector<int>{1}));
  const HandModel armar = HandModel::Load(kHands / "armar6.json");
  const auto chain = armar.JointChain(armar.LinkIndex("ring_distal"));
  ASSERT_EQ(chain.size(), 2u);
  EXPECT_EQ(armar.joints()[static_cast<std::size_t>(chain[0])].name, "ring_mcp");
  EXPECT_EQ(armar.joints()[static_cast<std::size_t>(chain[1])].name, "ring_pip");
  ExpectThrowWith<InvalidArgument>([&] { armar.JointValues({0.0}); }, {"1 actuator values for 2 actuators"});
  ExpectThrowWith<InvalidArgument>([&] { armar.Preshape("pinch"); }, {"no preshape 'pinch'", "open"});
}

std::string Minimal(const std::string& joints_override = "",
                    const std::string& friction = R"({"mu": 0.35})") {
  const std::string joints =
      joints_override.empty()
          ? R"([{"name": "j", "parent": "base", "child": "tip", "axis": [1, 0, 0], "limits": [0, 1]}])"
          : joints_override;
  return R"({"format": "vhgrasp.hand/1", "name": "t",
    "links": [{"name": "base", "shapes": [{"type": "sphere", "radius_m": 0.01}]}, {"name": "tip"}],
    "joints": )" +
         joints + R"(,
    "actuators": [{"name": "a", "joints": {"j": 1.0}, "closed": 1.0}],
    "tcp": {"xyz": [0, 0, 0.01]}, "preshapes": {"open": {"a": 0}}, "friction": )" +
         friction + "}";
}

TEST(HandModel, BadFilesNameTheFileAndTheField) {
  EXPECT_NO_THROW(HandModel::Parse(Minimal(), "t.json"));
  EXPECT_EQ(HandModel::Parse(Minimal(), "t.json").wrist_lift_m(), 0.0);  // absent: the wrist holds
  {
    std::string lifting = Minimal();
    lifting.insert(lifting.find('{') + 1, R"("wrist_lift_m": 0.5, )");
    ExpectThrowWith<FormatError>([&] { HandModel::Parse(lifting, "t.json"); },
                                 {"t.json", "wrist_lift_m", "[0, 0.1] m", "0.5"});
  }
  ExpectThrowWith<FormatError>([] { HandModel::Parse("{", "t.json"); }, {"t.json", "not valid JSON"});
  // Found by tools/fuzz.sh (text_fuzz): a number too large for a double threw nlohmann's out_of_range.
  ExpectThrowWith<FormatError>([] { HandModel::Parse("55e851h, 0", "t.json"); },
                               {"t.json", "not valid JSON"});
  ExpectThrowWith<FormatError>(
      [] {
        HandModel::Parse(
            Minimal(
                R"([{"name": "j", "parent": "plam", "child": "tip", "axis": [1, 0, 0], "limits": [0, 1]}])"),
            "t.json");
      },
      {"t.json: joints[0].parent", "no link named 'plam'"});
  ExpectThrowWith<FormatError>(
      [] {
        HandModel::Parse(
            Minimal(
                R"([{"name": "j", "parent": "base", "child": "tip", "axis": [0, 0, 0], "limits": [0, 1]}])"),
            "t.json");
      },
      {"joints[0].axis", "non-zero"});
  ExpectThrowWith<FormatError>(
      [] {
        HandModel::Parse(Minimal(R"([{"name": "j", "parent": "base", "child": "tip", "axis": [1, 0, 0]}])"),
                         "t.json");
      },
      {"joints[0].limits", "missing"});
  ExpectThrowWith<FormatError>([] { HandModel::Parse(Minimal("", R"({"mu": -1})"), "t.json"); },
                               {"friction.mu", "> 0"});
  ExpectThrowWith<FormatError>(
      [] { HandModel::Parse(Minimal("", R"({"mu": 0.3, "contact_model": "hard"})"), "t.json"); },
      {"friction.contact_model", "'hard'"});
  // A cone of 100 000 edges once took 1.1 GB and 1e9 overflowed the int: both are refused by name.
  for (const char* edges : {"100000", "1e9", "2", "8.5"}) {
    ExpectThrowWith<FormatError>(
        [&] {
          HandModel::Parse(Minimal("", std::string(R"({"mu": 0.3, "cone_edges": )") + edges + "}"), "t.json");
        },
        {"friction.cone_edges", "an integer in [3, 64]"});
  }
  EXPECT_EQ(HandModel::Parse(Minimal("", R"({"mu": 0.3, "cone_edges": 64})"), "t.json").friction().cone_edges,
            64);
  ExpectThrowWith<FormatError>([] { HandModel::Parse(Minimal("[]"), "t.json"); },
                               {"links[1]", "attached by no joint"});
  ExpectThrowWith<IoError>([] { HandModel::Load("/nonexistent/hand.json"); }, {"no such file"});
  // Physical ranges: a 1e300 m capsule, a 1e30 m sphere or a joint 1e308 m away gave "force closure: yes".
  const std::string base = Minimal();
  const auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = base;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  ExpectThrowWith<FormatError>(
      [&] { HandModel::Parse(replaced(R"("radius_m": 0.01)", R"("radius_m": 1e30)"), "t.json"); },
      {"t.json: links[0].shapes[0].radius_m", "in [1e-04, 2] m", "1e+30"});
  ExpectThrowWith<FormatError>(
      [&] {
        HandModel::Parse(replaced(R"("type": "sphere", "radius_m": 0.01)",
                                  R"("type": "capsule", "radius_m": 0.01, "length_m": 1e300)"),
                         "t.json");
      },
      {"links[0].shapes[0].length_m", "1e+300"});
  ExpectThrowWith<FormatError>(
      [&] {
        HandModel::Parse(
            replaced(R"("axis": [1, 0, 0])", R"("origin": {"xyz": [1e308, 0, 0]}, "axis": [1, 0, 0])"),
            "t.json");
      },
      {"joints[0].origin.xyz[0]", "in [-2, 2] m"});
  ExpectThrowWith<FormatError>(
      [&] { HandModel::Parse(replaced(R"("limits": [0, 1])", R"("limits": [0, 100])"), "t.json"); },
      {"joints[0].limits[1]", "rad", "found 100"});
  ExpectThrowWith<FormatError>(
      [&] { HandModel::Parse(replaced(R"("xyz": [0, 0, 0.01])", R"("xyz": [0, 0, 1e10])"), "t.json"); },
      {"tcp.xyz[2]", "found 1e+10"});
  ExpectThrowWith<FormatError>([] { HandModel::Parse(Minimal("", R"({"mu": 1e9})"), "t.json"); },
                               {"friction.mu", "(0, 10]"});
}

}  // namespace
}  // namespace vhgrasp::hand

namespace vhgrasp::hand {
namespace {

TEST(HandModel, GeometryMeshIsClosedPerShapeWithTheShapesVolume) {
  const std::string text = R"({"format": "vhgrasp.hand/1", "name": "shapes",
    "links": [{"name": "b", "shapes": [{"type": "box", "size": [0.02, 0.04, 0.06]}]},
              {"name": "c", "shapes": [{"type": "cylinder", "radius_m": 0.01, "length_m": 0.05}]},
              {"name": "k", "shapes": [{"type": "capsule", "radius_m": 0.01, "length_m": 0.03}]},
              {"name": "s", "shapes": [{"type": "sphere", "radius_m": 0.02}]}],
    "joints": [{"name": "j1", "parent": "b", "child": "c", "axis": [1, 0, 0], "limits": [0, 1], "origin": {"xyz": [0.1, 0, 0]}},
               {"name": "j2", "parent": "b", "child": "k", "axis": [1, 0, 0], "limits": [0, 1], "origin": {"xyz": [0.2, 0, 0]}},
               {"name": "j3", "parent": "b", "child": "s", "axis": [1, 0, 0], "limits": [0, 1], "origin": {"xyz": [0.3, 0, 0]}}],
    "actuators": [{"name": "a", "joints": {"j1": 1}, "closed": 1}], "tcp": {}, "preshapes": {"open": {"a": 0}},
    "friction": {"mu": 0.3}})";
  const HandModel h = HandModel::Parse(text, "shapes.json");
  const TriangleMesh m = h.GeometryMesh(Eigen::VectorXd::Zero(3), 64);
  // The sum of the four shapes' volumes (tessellation costs < 1.5 %).
  const double pi = std::numbers::pi;
  const double expected =
      0.02 * 0.04 * 0.06 + pi * 1e-4 * 0.05 + (pi * 1e-4 * 0.03 + 4.0 / 3 * pi * 1e-6) + 4.0 / 3 * pi * 8e-6;
  EXPECT_NEAR(meshing::SignedVolume(m), expected, 0.015 * expected);
  EXPECT_TRUE(meshing::IsWatertight(m));  // every shape closed and consistently oriented
}

}  // namespace
}  // namespace vhgrasp::hand
