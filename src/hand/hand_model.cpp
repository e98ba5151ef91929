#include "vhgrasp/hand/hand_model.hpp"
#include "io/json_read.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp::hand {
namespace {

using json = nlohmann::json;
constexpr double kMinLengthM = HandModel::kMinLengthM;
constexpr double kMaxLengthM = HandModel::kMaxLengthM;
constexpr double kMaxAngleRad = HandModel::kMaxAngleRad;

/// Reads fields of one JSON document, naming the file and the field path in every error.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const std::string& where, const std::string& message) const {
    throw FormatError(source_, where, message);
  }

  const json& Require(const json& j, const std::string& where, const char* key) const {
    if (!j.is_object()) Fail(where, "expected an object");
    const auto it = j.find(key);
    if (it == j.end()) Fail(Join(where, key), "missing (required)");
    return *it;
  }

  std::string String(const json& j, const std::string& where) const {
    if (!j.is_string()) Fail(where, "expected a string, found " + io::detail::Brief(j));
    return j.get<std::string>();
  }

  double Number(const json& j, const std::string& where) const {
    if (!j.is_number()) Fail(where, "expected a number, found " + io::detail::Brief(j));
    const double v = j.get<double>();
    if (!std::isfinite(v)) Fail(where, "expected a finite number");
    return v;
  }

  double Positive(const json& j, const std::string& where) const {
    const double v = Number(j, where);
    if (!(v > 0.0)) Fail(where, "expected a number > 0, found " + FormatValue(v));
    return v;
  }

  /// A number in [lo, hi], the physical range of the field (a hand is millimetres to a metre or two: a
  /// capsule of 1e300 m made Eigen loop and still reported force closure).
  double InRange(const json& j, const std::string& where, double lo, double hi, const char* unit) const {
    const double v = Number(j, where);
    if (!(v >= lo && v <= hi)) {
      Fail(where, "expected a number in [" + FormatValue(lo) + ", " + FormatValue(hi) + "] " + unit +
                      ", found " + FormatValue(v));
    }
    return v;
  }
  /// A side, radius or length [m].
  double Length(const json& j, const std::string& where) const {
    return InRange(j, where, kMinLengthM, kMaxLengthM, "m");
  }

  Eigen::Vector3d Vector3(const json& j, const std::string& where) const {
    if (!j.is_array() || j.size() != 3) Fail(where, "expected 3 numbers, found " + io::detail::Brief(j));
    return {Number(j[0], where + "[0]"), Number(j[1], where + "[1]"), Number(j[2], where + "[2]")};
  }
  /// Three numbers, each in [lo, hi].
  Eigen::Vector3d Vector3In(const json& j, const std::string& where, double lo, double hi,
                            const char* unit) const {
    if (!j.is_array() || j.size() != 3) Fail(where, "expected 3 numbers, found " + io::detail::Brief(j));
    return {InRange(j[0], where + "[0]", lo, hi, unit), InRange(j[1], where + "[1]", lo, hi, unit),
            InRange(j[2], where + "[2]", lo, hi, unit)};
  }

  /// {"xyz": [x, y, z], "rpy": [roll, pitch, yaw]} (URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)); both
  /// optional.
  Eigen::Isometry3d Pose(const json& j, const std::string& where) const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    if (j.is_null()) return T;
    if (!j.is_object()) Fail(where, "expected {\"xyz\": [...], \"rpy\": [...]}");
    if (j.contains("xyz"))
      T.translation() = Vector3In(j["xyz"], Join(where, "xyz"), -kMaxLengthM, kMaxLengthM, "m");
    if (j.contains("rpy")) {
      const Eigen::Vector3d rpy = Vector3In(j["rpy"], Join(where, "rpy"), -kMaxAngleRad, kMaxAngleRad, "rad");
      T.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                    Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                       .toRotationMatrix();
    }
    return T;
  }

  static std::string Join(const std::string& where, const std::string& key) {
    return where.empty() ? key : where + "." + key;
  }
  static std::string Index(const std::string& where, std::size_t i) {
    return where + "[" + std::to_string(i) + "]";
  }

 private:
  std::string source_;
};

Shape ParseShape(const Reader& r, const json& j, const std::string& where) {
  Shape s;
  const std::string type = r.String(r.Require(j, where, "type"), Reader::Join(where, "type"));
  if (type == "box") {
    s.type = Shape::Type::kBox;
    s.size =
        r.Vector3In(r.Require(j, where, "size"), Reader::Join(where, "size"), kMinLengthM, kMaxLengthM, "m");
  } else if (type == "sphere") {
    s.type = Shape::Type::kSphere;
    s.radius_m = r.Length(r.Require(j, where, "radius_m"), Reader::Join(where, "radius_m"));
  } else if (type == "capsule" || type == "cylinder") {
    s.type = type == "capsule" ? Shape::Type::kCapsule : Shape::Type::kCylinder;
    s.radius_m = r.Length(r.Require(j, where, "radius_m"), Reader::Join(where, "radius_m"));
    s.length_m = r.Length(r.Require(j, where, "length_m"), Reader::Join(where, "length_m"));
  } else {
    r.Fail(Reader::Join(where, "type"), "expected box, sphere, capsule or cylinder, found '" + type + "'");
  }
  if (j.contains("pose")) s.pose = r.Pose(j["pose"], Reader::Join(where, "pose"));
  return s;
}

}  // namespace

HandModel HandModel::Load(const std::filesystem::path& path) {
  return Parse(io::detail::ReadInputFile(path, 16u << 20, "hand file (JSON)"), path.string());
}

HandModel HandModel::Parse(const std::string& text, const std::string& source) {
  const Reader r(source);
  json doc;
  try {
    doc = io::detail::ParseBounded(text);
  } catch (const io::detail::JsonTooDeep& e) {
    r.Fail("", std::string("not valid JSON: ") + e.what());
  } catch (const json::parse_error& e) {
    r.Fail("byte " + std::to_string(e.byte), std::string("not valid JSON: ") + e.what());
  } catch (const json::exception& e) {  // found by the fuzzer: "5e851" is out_of_range, not a parse_error
    r.Fail("", std::string("not valid JSON: ") + e.what());
  }
  HandModel h;
  const std::string format = r.String(r.Require(doc, "", "format"), "format");
  if (format != "vhgrasp.hand/1") r.Fail("format", "expected \"vhgrasp.hand/1\", found \"" + format + "\"");
  h.name_ = r.String(r.Require(doc, "", "name"), "name");

  // Links.
  const json& links = r.Require(doc, "", "links");
  if (!links.is_array() || links.empty()) r.Fail("links", "expected a non-empty array");
  for (std::size_t i = 0; i < links.size(); ++i) {
    const std::string where = Reader::Index("links", i);
    Link link;
    link.name = r.String(r.Require(links[i], where, "name"), where + ".name");
    if (h.LinkIndex(link.name) >= 0) r.Fail(where + ".name", "duplicate link name '" + link.name + "'");
    if (links[i].contains("shapes")) {
      const json& shapes = links[i]["shapes"];
      if (!shapes.is_array()) r.Fail(where + ".shapes", "expected an array");
      for (std::size_t k = 0; k < shapes.size(); ++k) {
        link.shapes.push_back(ParseShape(r, shapes[k], Reader::Index(where + ".shapes", k)));
      }
    }
    if (links[i].contains("pad")) {
      if (!links[i]["pad"].is_boolean()) r.Fail(where + ".pad", "expected true or false");
      link.is_pad = links[i]["pad"].get<bool>();
    }
    h.links_.push_back(std::move(link));
  }

  // Joints, each making its child a child of its parent; the tree must be connected with links[0] as the
  // base.
  const json& joints = r.Require(doc, "", "joints");
  if (!joints.is_array()) r.Fail("joints", "expected an array");
  h.parent_joint_.assign(h.links_.size(), -1);
  std::vector<Joint> unordered;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const std::string where = Reader::Index("joints", i);
    Joint joint;
    joint.name = r.String(r.Require(joints[i], where, "name"), where + ".name");
    for (const Joint& other : unordered) {
      if (other.name == joint.name) r.Fail(where + ".name", "duplicate joint name '" + joint.name + "'");
    }
    const std::string type =
        joints[i].contains("type") ? r.String(joints[i]["type"], where + ".type") : "revolute";
    if (type == "revolute") {
      joint.type = Joint::Type::kRevolute;
    } else if (type == "prismatic") {
      joint.type = Joint::Type::kPrismatic;
    } else {
      r.Fail(where + ".type", "expected revolute or prismatic, found '" + type + "'");
    }
    const std::string parent = r.String(r.Require(joints[i], where, "parent"), where + ".parent");
    const std::string child = r.String(r.Require(joints[i], where, "child"), where + ".child");
    joint.parent = h.LinkIndex(parent);
    joint.child = h.LinkIndex(child);
    if (joint.parent < 0) r.Fail(where + ".parent", "no link named '" + parent + "'");
    if (joint.child < 0) r.Fail(where + ".child", "no link named '" + child + "'");
    if (joint.child == 0) r.Fail(where + ".child", "the base link (links[0]) cannot be a joint's child");
    if (h.parent_joint_[static_cast<std::size_t>(joint.child)] >= 0) {
      r.Fail(where + ".child", "link '" + child + "' already has a parent joint");
    }
    h.parent_joint_[static_cast<std::size_t>(joint.child)] = static_cast<int>(i);
    if (joints[i].contains("origin")) joint.origin = r.Pose(joints[i]["origin"], where + ".origin");
    joint.axis = r.Vector3(r.Require(joints[i], where, "axis"), where + ".axis");
    if (!(joint.axis.norm() > 1e-9)) r.Fail(where + ".axis", "expected a non-zero direction");
    joint.axis.normalize();
    const json& limits = r.Require(joints[i], where, "limits");
    if (!limits.is_array() || limits.size() != 2) r.Fail(where + ".limits", "expected [lower, upper]");
    const bool revolute = joint.type == Joint::Type::kRevolute;
    const double reach = revolute ? kMaxAngleRad : kMaxLengthM;
    const char* unit = revolute ? "rad" : "m";
    joint.lower = r.InRange(limits[0], where + ".limits[0]", -reach, reach, unit);
    joint.upper = r.InRange(limits[1], where + ".limits[1]", -reach, reach, unit);
    if (!(joint.lower <= joint.upper)) r.Fail(where + ".limits", "expected lower <= upper");
    unordered.push_back(joint);
  }
  for (std::size_t l = 1; l < h.links_.size(); ++l) {
    if (h.parent_joint_[l] < 0) {
      r.Fail("links[" + std::to_string(l) + "]", "link '" + h.links_[l].name + "' is attached by no joint");
    }
  }
  // Order joints root first (a parent link's pose is known before its children's) and reject cycles.
  std::vector<char> placed(h.links_.size(), 0);
  placed[0] = 1;
  std::vector<int> order_of(unordered.size(), -1);
  while (h.joints_.size() < unordered.size()) {
    bool progress = false;
    for (std::size_t i = 0; i < unordered.size(); ++i) {
      const Joint& j = unordered[i];
      if (order_of[i] >= 0 || !placed[static_cast<std::size_t>(j.parent)]) continue;
      order_of[i] = static_cast<int>(h.joints_.size());
      h.joints_.push_back(j);
      placed[static_cast<std::size_t>(j.child)] = 1;
      progress = true;
    }
    if (!progress) r.Fail("joints", "the joints form a cycle or do not reach the base link");
  }
  for (auto& pj : h.parent_joint_) {
    if (pj >= 0) pj = order_of[static_cast<std::size_t>(pj)];
  }

  // Actuators (couplings).
  const json& actuators = r.Require(doc, "", "actuators");
  if (!actuators.is_array() || actuators.empty()) r.Fail("actuators", "expected a non-empty array");
  std::vector<char> driven(h.joints_.size(), 0);
  for (std::size_t i = 0; i < actuators.size(); ++i) {
    const std::string where = Reader::Index("actuators", i);
    Actuator a;
    a.name = r.String(r.Require(actuators[i], where, "name"), where + ".name");
    a.closed = r.Number(r.Require(actuators[i], where, "closed"), where + ".closed");
    const json& coupled = r.Require(actuators[i], where, "joints");
    if (!coupled.is_object() || coupled.empty()) {
      r.Fail(where + ".joints", "expected {\"joint name\": ratio, ...} with at least one joint");
    }
    for (const auto& [joint_name, ratio] : coupled.items()) {
      const int index = h.JointIndex(joint_name);
      if (index < 0) r.Fail(where + ".joints", "no joint named '" + joint_name + "'");
      if (driven[static_cast<std::size_t>(index)]) {
        r.Fail(where + ".joints", "joint '" + joint_name + "' is already driven by another actuator");
      }
      driven[static_cast<std::size_t>(index)] = 1;
      a.joints.emplace_back(index, r.Number(ratio, where + ".joints." + joint_name));
    }
    h.actuators_.push_back(std::move(a));
  }

  // TCP, aperture, preshapes, friction.
  const json& tcp = r.Require(doc, "", "tcp");
  h.tcp_ = r.Pose(tcp, "tcp");
  if (doc.contains("aperture_m")) h.aperture_m_ = r.Length(doc["aperture_m"], "aperture_m");
  if (doc.contains("wrist_lift_m"))
    h.wrist_lift_m_ = r.InRange(doc["wrist_lift_m"], "wrist_lift_m", 0.0, 0.1, "m");
  const json& preshapes = r.Require(doc, "", "preshapes");
  if (!preshapes.is_object()) r.Fail("preshapes", "expected {\"name\": {\"actuator\": value, ...}, ...}");
  for (const auto& [name, values] : preshapes.items()) {
    const std::string where = "preshapes." + name;
    if (!values.is_object()) r.Fail(where, "expected {\"actuator\": value, ...}");
    std::vector<double> v(h.actuators_.size(), 0.0);
    for (const auto& item : values.items()) {
      const std::string& actuator = item.key();
      const json& value = item.value();
      const auto it = std::find_if(h.actuators_.begin(), h.actuators_.end(),
                                   [&](const Actuator& a) { return a.name == actuator; });
      if (it == h.actuators_.end()) r.Fail(where, "no actuator named '" + actuator + "'");
      v[static_cast<std::size_t>(it - h.actuators_.begin())] = r.Number(value, where + "." + actuator);
    }
    h.preshapes_[name] = v;
  }
  if (!h.preshapes_.count("open")) r.Fail("preshapes", "missing the 'open' preshape");
  const json& friction = r.Require(doc, "", "friction");
  h.friction_.mu = r.Positive(r.Require(friction, "friction", "mu"), "friction.mu");
  if (h.friction_.mu > 10.0)
    r.Fail("friction.mu", "expected a coefficient in (0, 10], found " + FormatValue(h.friction_.mu));
  if (friction.contains("contact_model")) {
    const std::string model = r.String(friction["contact_model"], "friction.contact_model");
    if (model != "point" && model != "soft_finger") {
      r.Fail("friction.contact_model", "expected point or soft_finger, found '" + model + "'");
    }
    h.friction_.model = ParseContactModel(model);
  }
  if (friction.contains("torsion_m"))
    h.friction_.torsion_m = r.InRange(friction["torsion_m"], "friction.torsion_m", 0.0, 0.1, "m");
  if (friction.contains("cone_edges")) {
    const double edges = r.Number(friction["cone_edges"], "friction.cone_edges");
    if (!(edges >= 3 && edges <= FrictionModel::kMaxConeEdges && edges == std::floor(edges))) {
      r.Fail("friction.cone_edges", "expected an integer in [3, " +
                                        std::to_string(FrictionModel::kMaxConeEdges) + "], found " +
                                        FormatValue(edges));
    }
    h.friction_.cone_edges = static_cast<int>(edges);
  }
  try {
    h.friction_.Validate();
  } catch (const InvalidArgument& e) {
    r.Fail("friction", e.what());
  }
  return h;
}

int HandModel::LinkIndex(const std::string& name) const {
  for (std::size_t i = 0; i < links_.size(); ++i) {
    if (links_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

int HandModel::JointIndex(const std::string& name) const {
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    if (joints_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

std::vector<double> HandModel::Preshape(const std::string& name) const {
  const auto it = preshapes_.find(name);
  if (it == preshapes_.end()) {
    std::string known;
    for (const auto& [n, v] : preshapes_) known += (known.empty() ? "" : ", ") + n;
    throw InvalidArgument("hand '" + name_ + "': no preshape '" + name + "' (known: " + known + ")");
  }
  return it->second;
}

Eigen::VectorXd HandModel::JointValues(const std::vector<double>& actuator_values) const {
  if (actuator_values.size() != actuators_.size()) {
    throw InvalidArgument("hand '" + name_ + "': " + std::to_string(actuator_values.size()) +
                          " actuator values for " + std::to_string(actuators_.size()) + " actuators");
  }
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(joints_.size()));
  for (std::size_t a = 0; a < actuators_.size(); ++a) {
    for (const auto& [joint, ratio] : actuators_[a].joints) {
      const Joint& j = joints_[static_cast<std::size_t>(joint)];
      q(joint) = std::clamp(ratio * actuator_values[a], j.lower, j.upper);
    }
  }
  return q;
}

std::vector<Eigen::Isometry3d> HandModel::LinkPoses(const Eigen::VectorXd& joint_values) const {
  if (joint_values.size() != static_cast<Eigen::Index>(joints_.size())) {
    throw InvalidArgument("hand '" + name_ + "': " + std::to_string(joint_values.size()) +
                          " joint values for " + std::to_string(joints_.size()) + " joints");
  }
  std::vector<Eigen::Isometry3d> poses(links_.size(), Eigen::Isometry3d::Identity());
  for (std::size_t i = 0; i < joints_.size(); ++i) {  // root first
    const Joint& j = joints_[i];
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    const double q = joint_values(static_cast<Eigen::Index>(i));
    if (j.type == Joint::Type::kRevolute) {
      motion.linear() = Eigen::AngleAxisd(q, j.axis).toRotationMatrix();
    } else {
      motion.translation() = q * j.axis;
    }
    poses[static_cast<std::size_t>(j.child)] = poses[static_cast<std::size_t>(j.parent)] * j.origin * motion;
  }
  return poses;
}

namespace {

/// Appends a tessellated shape, transformed by T, to vertices/faces (outward faces).
void AppendShape(const Shape& s, const Eigen::Isometry3d& T, int segments,
                 std::vector<Eigen::Vector3f>& vertices, std::vector<Eigen::Vector3i>& faces) {
  const int base = static_cast<int>(vertices.size());
  const auto add = [&](const Eigen::Vector3d& p) { vertices.push_back((T * p).cast<float>()); };
  if (s.type == Shape::Type::kBox) {
    for (int k = 0; k < 8; ++k) {
      add((Eigen::Vector3d((k & 1), (k >> 1) & 1, (k >> 2) & 1) - Eigen::Vector3d::Constant(0.5))
              .cwiseProduct(s.size));
    }
    static const int kFaces[12][3] = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                                      {2, 7, 3}, {2, 6, 7}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
    for (const auto& f : kFaces) faces.emplace_back(base + f[0], base + f[1], base + f[2]);
    return;
  }
  // Sphere, capsule and cylinder as latitude rings between two poles along z.
  const double r = s.radius_m;
  const double half = s.type == Shape::Type::kSphere ? 0.0 : 0.5 * s.length_m;
  std::vector<std::pair<double, double>> rings;  // (z, radius)
  if (s.type == Shape::Type::kCylinder) {
    rings = {{-half, r}, {half, r}};
  } else {
    const int lat = std::max(2, segments / 4);
    for (int i = 1; i <= lat; ++i) {  // lower cap, then upper cap (they coincide for a sphere's equator)
      const double a = -0.5 * std::numbers::pi + 0.5 * std::numbers::pi * i / lat;
      rings.emplace_back(-half + r * std::sin(a), r * std::cos(a));
    }
    for (int i = s.type == Shape::Type::kSphere ? 1 : 0; i < lat; ++i) {
      const double a = 0.5 * std::numbers::pi * i / lat;
      rings.emplace_back(half + r * std::sin(a), r * std::cos(a));
    }
  }
  const double bottom = s.type == Shape::Type::kCylinder ? -half : -half - r;
  const double top = s.type == Shape::Type::kCylinder ? half : half + r;
  add(Eigen::Vector3d(0, 0, bottom));
  for (const auto& [z, rr] : rings) {
    for (int k = 0; k < segments; ++k) {
      const double a = 2 * std::numbers::pi * k / segments;
      add(Eigen::Vector3d(rr * std::cos(a), rr * std::sin(a), z));
    }
  }
  add(Eigen::Vector3d(0, 0, top));
  const int n = static_cast<int>(rings.size());
  const int south = base;
  const int north = base + 1 + n * segments;
  const auto at = [&](int ring, int k) { return base + 1 + ring * segments + (k % segments); };
  for (int k = 0; k < segments; ++k) {
    faces.emplace_back(south, at(0, k + 1), at(0, k));
    for (int ring = 0; ring + 1 < n; ++ring) {
      faces.emplace_back(at(ring, k), at(ring, k + 1), at(ring + 1, k + 1));
      faces.emplace_back(at(ring, k), at(ring + 1, k + 1), at(ring + 1, k));
    }
    faces.emplace_back(north, at(n - 1, k), at(n - 1, k + 1));
  }
}

}  // namespace

TriangleMesh HandModel::GeometryMesh(const Eigen::VectorXd& joint_values, int segments) const {
  const auto poses = LinkPoses(joint_values);
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> faces;
  for (std::size_t l = 0; l < links_.size(); ++l) {
    for (const Shape& s : links_[l].shapes)
      AppendShape(s, poses[l] * s.pose, std::max(4, segments), vertices, faces);
  }
  TriangleMesh mesh = TriangleMesh::FromLists(vertices, faces);
  return mesh;
}

std::vector<int> HandModel::JointChain(int link) const {
  std::vector<int> chain;
  for (int l = link; l > 0 && parent_joint_[static_cast<std::size_t>(l)] >= 0;) {
    const int j = parent_joint_[static_cast<std::size_t>(l)];
    chain.push_back(j);
    l = joints_[static_cast<std::size_t>(j)].parent;
  }
  std::reverse(chain.begin(), chain.end());
  return chain;
}

}  // namespace vhgrasp::hand
