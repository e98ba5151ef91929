#pragma once
/// \file
/// A gripper's description: kinematic tree, coupled joints driven by actuators, collision geometry, TCP,
/// preshapes and contact friction (design §5 "Hand and closing"). The file format is documented in README.md.

#include <Eigen/Geometry>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "vhgrasp/core/friction.hpp"
#include "vhgrasp/core/triangle_mesh.hpp"

namespace vhgrasp::hand {

/// A collision primitive in its link's frame. Capsules and cylinders run along their own z axis.
struct Shape {
  enum class Type { kBox, kSphere, kCapsule, kCylinder };
  Type type = Type::kBox;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();          ///< box: side lengths [m]
  double radius_m = 0.0;                                   ///< sphere, capsule, cylinder
  double length_m = 0.0;                                   ///< capsule (between the cap centres), cylinder
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< in the link frame
};

struct Link {
  std::string name;
  std::vector<Shape> shapes;
  bool is_pad = false;  ///< a flat gripper pad: its contacts are spread over the overlap with the object
};

struct Joint {
  enum class Type { kRevolute, kPrismatic };
  std::string name;
  Type type = Type::kRevolute;
  int parent = -1;                                           ///< link index
  int child = -1;                                            ///< link index
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  ///< child frame at q = 0, in the parent frame
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();           ///< unit, in the child frame at q = 0
  double lower = 0.0;                                        ///< limits [rad] or [m]
  double upper = 0.0;
};

/// One motor driving several joints: q_joint = ratio · value (clamped to the joint's limits). Closing is
/// increasing value from the preshape to `closed`.
struct Actuator {
  std::string name;
  std::vector<std::pair<int, double>> joints;  ///< (joint index, ratio)
  double closed = 0.0;                         ///< value at full closure
};

/// The hand, immutable after loading and safe to share between threads.
class HandModel {
 public:
  /// The physical ranges a hand file's values must lie in: sides, radii, lengths and the aperture in
  /// [kMinLengthM, kMaxLengthM]; positions (xyz) and prismatic limits within ±kMaxLengthM; angles (rpy) and
  /// revolute limits within ±kMaxAngleRad; friction μ in (0, 10], torsion_m in [0, 0.1]. Raise them here.
  static constexpr double kMinLengthM = 1e-4;
  static constexpr double kMaxLengthM = 2.0;
  static constexpr double kMaxAngleRad = 2.0 * 3.14159265358979323846;

  /// Reads and validates a hand file (JSON, format "vhgrasp.hand/1"). Throws IoError or FormatError naming
  /// the file and the field ("joints[3].parent: no link named 'plam'"), or a value outside the ranges above.
  static HandModel Load(const std::filesystem::path& path);
  /// The same from text; source names it in errors.
  static HandModel Parse(const std::string& text, const std::string& source);

  const std::string& name() const { return name_; }
  const std::vector<Link>& links() const { return links_; }
  const std::vector<Joint>& joints() const { return joints_; }
  const std::vector<Actuator>& actuators() const { return actuators_; }
  /// The TCP frame G in the base link's frame: z = approach, y = closing direction (design §2).
  const Eigen::Isometry3d& tcp() const { return tcp_; }
  const FrictionModel& friction() const { return friction_; }
  /// The widest object the hand is meant to close around [m] (file field `aperture_m`; 0 when the file has
  /// none). Planners scale their size thresholds with it.
  double aperture_m() const { return aperture_m_; }
  /// How far the wrist yields upward while the hand closes near a table [m] (file field `wrist_lift_m`, in
  /// [0, 0.1]; 0 when absent: the wrist holds, as in the paper's simulation). A compliant arm lets a
  /// fingertip pressed on the table slide inward along it instead of stopping: Closer raises the hand along
  /// the table's normal, by at most this much in all.
  double wrist_lift_m() const { return wrist_lift_m_; }
  /// Preshape name → actuator values (one per actuator, in actuator order). Always has "open".
  const std::map<std::string, std::vector<double>>& preshapes() const { return preshapes_; }
  std::vector<double> Preshape(const std::string& name) const;

  int LinkIndex(const std::string& name) const;   ///< −1 when absent
  int JointIndex(const std::string& name) const;  ///< −1 when absent

  /// Joint values (one per joint) for actuator values (one per actuator), each clamped to its limits.
  Eigen::VectorXd JointValues(const std::vector<double>& actuator_values) const;
  /// Every link's frame in the base link's frame for the given joint values.
  std::vector<Eigen::Isometry3d> LinkPoses(const Eigen::VectorXd& joint_values) const;
  /// The hand's collision geometry as one triangle mesh in the base frame (for viewing; capsules, cylinders
  /// and spheres are tessellated with `segments` around).
  TriangleMesh GeometryMesh(const Eigen::VectorXd& joint_values, int segments = 16) const;
  /// Joints from the base to the link (in order, root first), for adaptive closing.
  std::vector<int> JointChain(int link) const;

 private:
  std::string name_;
  std::vector<Link> links_;
  std::vector<Joint> joints_;  ///< topologically ordered: a joint's parent link is placed before its child
  std::vector<Actuator> actuators_;
  std::vector<int> parent_joint_;  ///< per link, −1 for the base
  Eigen::Isometry3d tcp_ = Eigen::Isometry3d::Identity();
  FrictionModel friction_;
  double aperture_m_ = 0.0;
  double wrist_lift_m_ = 0.0;
  std::map<std::string, std::vector<double>> preshapes_;
};

}  // namespace vhgrasp::hand
