#include "vhgrasp/planning/grasp_trial.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/hand/collision.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
#include "vhgrasp/quality/force_closure.hpp"
#include "vhgrasp/quality/wrench_space.hpp"

namespace vhgrasp::planning {

std::string_view ToString(TrialOutcome outcome) {
  switch (outcome) {
    case TrialOutcome::kAccepted:
      return "accepted";
    case TrialOutcome::kNoContact:
      return "no_contact_on_approach";
    case TrialOutcome::kStartsInCollision:
      return "starts_in_collision";
    case TrialOutcome::kBelowObstacle:
      return "below_table";
    case TrialOutcome::kNoContacts:
      return "no_contacts_after_closing";
    case TrialOutcome::kNotForceClosure:
      return "not_force_closure";
    case TrialOutcome::kLowQuality:
      return "below_min_quality";
    case TrialOutcome::kDuplicate:
      return "duplicate";
  }
  return "unknown";
}

void GraspTrial::Options::Validate() const {
  execution.Validate();
  if (!(min_quality >= 0.0 && min_quality <= 1.0)) {
    throw InvalidArgument("GraspTrial::Options::min_quality = " + FormatValue(min_quality) +
                          "; must be in [0, 1] (epsilon of unit-scaled wrenches)");
  }
  if (obstacle_plane &&
      !(obstacle_plane->allFinite() && std::abs(obstacle_plane->head<3>().norm() - 1.0) < 1e-6)) {
    throw InvalidArgument("GraspTrial::Options::obstacle_plane: expected (n, d) with a unit normal n");
  }
}

struct GraspTrial::Impl {
  TriangleMesh mesh;
  meshing::CollisionMesh collision_mesh;
  quality::GraspExecutor executor;
  Impl(const hand::HandModel& hand, const TriangleMesh& m, const quality::GraspExecutor::Options& o)
      : mesh(m), collision_mesh(m), executor(hand, collision_mesh, o) {}
};

namespace {

/// Open-hand geometry of every preshape in the TCP frame.
/// The vertices of the hand's geometry (8-segment cylinders) in the TCP frame, for actuator values or a
/// preshape.
Eigen::Matrix3Xf GeometryInTcp(const hand::HandModel& hand, const std::vector<double>& actuator_values) {
  TriangleMesh g = hand.GeometryMesh(hand.JointValues(actuator_values), 8);
  return (hand.tcp().inverse().cast<float>() * g.vertices.colwise().homogeneous()).topRows<3>();
}
Eigen::Matrix3Xf GeometryInTcp(const hand::HandModel& hand, const std::string& preshape) {
  return GeometryInTcp(hand, hand.Preshape(preshape));
}

}  // namespace

GraspTrial::GraspTrial(const hand::HandModel& hand, const TriangleMesh& mesh, Options options)
    : hand_(hand), options_(std::move(options)) {
  options_.Validate();
  if (mesh.num_faces() == 0) throw InvalidArgument("GraspTrial: the mesh has no faces");
  auto impl = std::make_unique<Impl>(hand, mesh, options_.execution);
  for (const auto& [name, values] : hand.preshapes()) {
    const Eigen::Matrix3Xf g = GeometryInTcp(hand, name);
    if (g.cols() > 0) hand_front_m_ = std::max(hand_front_m_, static_cast<double>(g.row(2).maxCoeff()));
  }
  impl_ = std::move(impl);
  centre_ = meshing::VolumeCentroid(mesh);
  lambda_ = quality::TorqueScale(mesh, centre_);
}

GraspTrial::~GraspTrial() = default;

const TriangleMesh& GraspTrial::mesh() const { return impl_->mesh; }

GraspTrial::Result GraspTrial::Run(const Eigen::Vector3d& target, const Eigen::Matrix3d& R,
                                   const std::string& preshape, const std::string& planner) const {
  if (!hand_.preshapes().count(preshape)) {
    throw InvalidArgument("GraspTrial: hand '" + hand_.name() + "' has no preshape '" + preshape + "'");
  }
  const Options& o = options_;
  const quality::GraspExecutor::Options& x = o.execution;
  const hand::HandCollision collision(hand_, impl_->collision_mesh);
  const Eigen::VectorXd q = hand_.JointValues(hand_.Preshape(preshape));
  const Eigen::Vector3d approach = R.col(2);
  const auto tcp_at = [&](double back) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = target - back * approach;
    return T;
  };
  // Start where no hand point can reach the mesh: every hand point lies at most hand_front_m_ ahead of the
  // TCP, every mesh vertex within `reach` of the target. The TCP may pass the target by the hand's forward
  // reach (a gripper's jaws slide past an edge until the palm touches), not farther.
  const Eigen::Vector3f t = target.cast<float>();
  const double reach =
      std::sqrt(static_cast<double>((impl_->mesh.vertices.colwise() - t).colwise().squaredNorm().maxCoeff()));
  const double back = reach + hand_front_m_ + 0.01;
  // An approach that does not descend toward the obstacle (the table) cannot touch anywhere higher than the
  // hand's forward reach past the target: when the open hand is below the obstacle even there, so it is at
  // G, and the approach is not worth making.
  const bool descends = o.obstacle_plane && o.obstacle_plane->head<3>().dot(approach) < 0.0;
  if (o.obstacle_plane && !descends &&
      hand::HandBelowPlane(hand_, *o.obstacle_plane, tcp_at(-hand_front_m_) * hand_.tcp().inverse(), q)) {
    Result early;
    early.outcome = TrialOutcome::kBelowObstacle;
    return early;
  }
  const hand::HandCollision::StepQuery query{x.closer.far_distance_m, x.closer.far_relative_error,
                                             x.contact_tolerance_m};
  Result result;
  std::optional<double> travel = quality::ApproachUntilContact(
      hand_, collision, q, tcp_at(back), back + hand_front_m_, x.contact_tolerance_m, query);
  if (descends) {
    // A descending approach stops at the table when the open hand reaches it before the estimate (a
    // gripper's jaws longer than the object is high), as the execution's guarded move does; the hand only
    // gets lower along it, so bisection finds the touch.
    const double end = travel ? *travel : back + hand_front_m_;
    const std::optional<double> to_table =
        quality::TravelUntilPlane(hand_, *o.obstacle_plane, tcp_at(back), q, end, x.contact_tolerance_m);
    if (!to_table) {
      result.outcome = TrialOutcome::kBelowObstacle;
      return result;
    }
    if (*to_table < end) travel = to_table;
  }
  if (!travel) {
    result.outcome = TrialOutcome::kNoContact;
    return result;
  }
  // G: where the approach first touches the estimate (or the table). A descending approach was checked
  // against the table above; one that does not may still end below it.
  const Eigen::Isometry3d G = tcp_at(back - *travel);
  if (o.obstacle_plane && !descends &&
      hand::HandBelowPlane(hand_, *o.obstacle_plane, G * hand_.tcp().inverse(), q)) {
    result.outcome = TrialOutcome::kBelowObstacle;
    return result;
  }
  const quality::Execution e = impl_->executor.Execute(G, preshape, o.obstacle_plane);
  if (!e.executed() || e.closing.starts_in_collision) {
    result.outcome = TrialOutcome::kStartsInCollision;
    return result;
  }
  const hand::ClosingResult& closing = e.closing;
  const Eigen::Isometry3d& T_tcp = closing.T_object_tcp;  // raised where the wrist yielded
  Grasp& g = result.grasp;
  g.pose_W = T_tcp;
  g.hand = hand_.name();
  g.planner = planner;
  g.preshape = preshape;
  for (std::size_t j = 0; j < hand_.joints().size(); ++j) {
    g.joints[hand_.joints()[j].name] = closing.joint_values(static_cast<Eigen::Index>(j));
  }
  g.contacts = closing.contacts;
  if (closing.contacts.empty()) {
    result.outcome = TrialOutcome::kNoContacts;
    return result;
  }
  // Most hypotheses are not in force closure: the linear program says so in ~2 ms, where the 6-D hull of
  // 100+ wrenches takes tens. The hull then gives ε for those that are (and has the last word at the
  // boundary, where the two exact tests may round differently).
  const Eigen::Matrix<double, 6, Eigen::Dynamic> wrenches =
      quality::ContactWrenches(closing.contacts, centre_, lambda_, hand_.friction());
  if (!quality::LinearProgramTest(wrenches)) {
    result.outcome = TrialOutcome::kNotForceClosure;
    return result;
  }
  const quality::HullQuality hull = quality::HullTest(wrenches);
  g.quality = hull.epsilon;
  g.score = hull.epsilon;
  if (!hull.force_closure) {
    result.outcome = TrialOutcome::kNotForceClosure;
  } else if (hull.epsilon < o.min_quality) {
    result.outcome = TrialOutcome::kLowQuality;
  } else {
    result.outcome = TrialOutcome::kAccepted;
  }
  return result;
}

bool IsDistinct(const Grasp& grasp, const std::vector<Grasp>& kept, double min_distance_m,
                double min_angle_rad, int roll_period) {
  const Eigen::Matrix3d half_turn = Eigen::Vector3d(-1.0, -1.0, 1.0).asDiagonal();  // about the TCP's z
  for (const Grasp& k : kept) {
    const double dp = (grasp.pose_W.translation() - k.pose_W.translation()).norm();
    const Eigen::Matrix3d relative = k.pose_W.linear().transpose() * grasp.pose_W.linear();
    double da = Eigen::AngleAxisd(relative).angle();
    if (roll_period == 2) da = std::min(da, Eigen::AngleAxisd(relative * half_turn).angle());
    if (dp < min_distance_m && da < min_angle_rad) return false;
  }
  return true;
}

int HandRollPeriod(const hand::HandModel& hand) {
  // The states the closing passes through: every preshape, and every actuator closed and half-closed.
  std::vector<std::vector<double>> states;
  for (const auto& [name, values] : hand.preshapes()) states.push_back(values);
  std::vector<double> closed, half;
  for (const hand::Actuator& a : hand.actuators()) {
    closed.push_back(a.closed);
    half.push_back(0.5 * a.closed);
  }
  states.push_back(closed);
  states.push_back(half);
  for (const std::vector<double>& state : states) {
    const Eigen::Matrix3Xf v = GeometryInTcp(hand, state);
    if (v.cols() == 0) return 1;
    for (Eigen::Index i = 0; i < v.cols(); ++i) {
      const Eigen::Vector3f turned(-v(0, i), -v(1, i), v(2, i));
      if (!((v.colwise() - turned).colwise().squaredNorm().minCoeff() <= 1e-8F)) return 1;
    }
  }
  return 2;
}

double HandAperture(const hand::HandModel& hand) {
  if (hand.aperture_m() > 0.0) return hand.aperture_m();
  const Eigen::Matrix3Xf g = GeometryInTcp(hand, "open");
  float lo = std::numeric_limits<float>::infinity();
  float hi = -lo;
  for (Eigen::Index i = 0; i < g.cols(); ++i) {
    if (g(2, i) <= 0.0F) continue;
    lo = std::min(lo, g(1, i));
    hi = std::max(hi, g(1, i));
  }
  return hi > lo ? static_cast<double>(hi - lo) : 0.0;
}

}  // namespace vhgrasp::planning
