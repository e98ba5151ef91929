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
  if (!(retreat_m >= 0.0 && retreat_m <= 0.1)) {
    throw InvalidArgument("GraspTrial::Options::retreat_m = " + FormatValue(retreat_m) +
                          "; must be in [0, 0.1]");
  }
  if (!(contact_tolerance_m > 0.0 && contact_tolerance_m <= 0.01)) {
    throw InvalidArgument("GraspTrial::Options::contact_tolerance_m = " + FormatValue(contact_tolerance_m) +
                          "; must be in (0, 0.01]");
  }
  if (!(min_quality >= 0.0)) {
    throw InvalidArgument("GraspTrial::Options::min_quality = " + FormatValue(min_quality) +
                          "; must be >= 0");
  }
  if (obstacle_plane &&
      !(obstacle_plane->allFinite() && std::abs(obstacle_plane->head<3>().norm() - 1.0) < 1e-6)) {
    throw InvalidArgument("GraspTrial::Options::obstacle_plane: expected (n, d) with a unit normal n");
  }
  closer.Validate();
}

struct GraspTrial::Impl {
  TriangleMesh mesh;
  hand::CollisionMesh collision_mesh;
  std::map<std::string, hand::Closer> closers;  ///< one per preshape
  explicit Impl(const TriangleMesh& m) : mesh(m), collision_mesh(m) {}
};

namespace {

/// Open-hand geometry of every preshape in the TCP frame.
Eigen::Matrix3Xf GeometryInTcp(const hand::HandModel& hand, const std::string& preshape) {
  TriangleMesh g = hand.GeometryMesh(hand.JointValues(hand.Preshape(preshape)), 8);
  return (hand.tcp().inverse().cast<float>() * g.vertices.colwise().homogeneous()).topRows<3>();
}

}  // namespace

GraspTrial::GraspTrial(const hand::HandModel& hand, const TriangleMesh& mesh, Options options)
    : hand_(hand), options_(std::move(options)) {
  options_.Validate();
  if (mesh.num_faces() == 0) throw InvalidArgument("GraspTrial: the mesh has no faces");
  auto impl = std::make_unique<Impl>(mesh);
  for (const auto& [name, values] : hand.preshapes()) {
    hand::Closer::Options c = options_.closer;
    c.preshape = name;
    impl->closers.emplace(name, hand::Closer(hand, c));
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
  const auto closer = impl_->closers.find(preshape);
  if (closer == impl_->closers.end()) {
    throw InvalidArgument("GraspTrial: hand '" + hand_.name() + "' has no preshape '" + preshape + "'");
  }
  const Options& o = options_;
  const hand::HandCollision collision(hand_, impl_->collision_mesh);
  const Eigen::VectorXd q = hand_.JointValues(hand_.Preshape(preshape));
  const Eigen::Vector3d approach = R.col(2);
  const auto tcp_at = [&](double back) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = target - back * approach;
    return T;
  };
  const auto base_at = [&](double back) { return tcp_at(back) * hand_.tcp().inverse(); };
  // Distance of the whole open hand to the mesh (< 0 or colliding: intersecting).
  const auto distance = [&](double back) {
    double d = std::numeric_limits<double>::infinity();
    const Eigen::Isometry3d base = base_at(back);
    for (std::size_t l = 0; l < hand_.links().size(); ++l) {
      const hand::LinkDistance ld = collision.Distance(static_cast<int>(l), base, q);
      d = std::min(d, ld.colliding ? -1.0 : ld.distance_m);
    }
    return d;
  };

  // Start where no hand point can reach the mesh: every hand point lies at most hand_front_m_ ahead of the
  // TCP, every mesh vertex within `reach` of the target.
  const Eigen::Vector3f t = target.cast<float>();
  const double reach =
      std::sqrt(static_cast<double>((impl_->mesh.vertices.colwise() - t).colwise().squaredNorm().maxCoeff()));
  double back = reach + hand_front_m_ + 0.01;
  // The TCP may pass the target by the hand's forward reach (a gripper's jaws slide past an edge until the
  // palm touches), not farther.
  const double last = -hand_front_m_;
  Result result;
  double free_back = back;
  double touching = std::numeric_limits<double>::quiet_NaN();
  // Lower bounds on every link's distance at the current position: a translation by s lowers each by at most
  // s, so only the link with the smallest bound is queried again (far links cost nothing).
  const std::size_t links = hand_.links().size();
  std::vector<double> bound(links, -1.0);  // < 0: unknown
  std::vector<char> fresh(links, 0);
  std::vector<double> last_distance(links, std::numeric_limits<double>::quiet_NaN());
  const hand::HandCollision::StepQuery step_query{o.closer.far_distance_m, o.closer.far_relative_error,
                                                  o.contact_tolerance_m};
  for (int iteration = 0; iteration < 1000; ++iteration) {
    double d = 0.0;
    for (;;) {
      std::size_t limiting = 0;
      for (std::size_t l = 1; l < links; ++l) {
        if (bound[l] < bound[limiting]) limiting = l;
      }
      if (fresh[limiting]) {
        d = bound[limiting];
        break;
      }
      // As in the closer: a far link needs only a loose lower bound (cheap), a near one an exact distance.
      const hand::LinkDistance ld = collision.StepDistance(static_cast<int>(limiting), base_at(back), q,
                                                           step_query, last_distance[limiting]);
      fresh[limiting] = 1;
      if (ld.colliding) {
        d = -1.0;
        break;
      }
      bound[limiting] = ld.distance_m;
    }
    if (d < 0.0) {
      // Stepped into the mesh (distances are exact only up to FCL's accuracy): bisect between the last free
      // position and here.
      double inside = back;
      while (free_back - inside > o.contact_tolerance_m) {
        const double mid = 0.5 * (free_back + inside);
        (distance(mid) < 0.0 ? inside : free_back) = mid;
      }
      touching = free_back;
      break;
    }
    free_back = back;
    if (d <= o.contact_tolerance_m) {
      touching = back;
      break;
    }
    if (back <= last) break;
    // A translation by d moves every hand point by d: it cannot pass through the mesh.
    const double next =
        std::max(last, back - std::max(d - 0.5 * o.contact_tolerance_m, 0.5 * o.contact_tolerance_m));
    const double step = back - next;
    back = next;
    for (std::size_t l = 0; l < links; ++l) {
      if (bound[l] >= 0.0) bound[l] = std::max(0.0, bound[l] - step);
      fresh[l] = 0;
    }
  }
  if (std::isnan(touching)) {
    result.outcome = TrialOutcome::kNoContact;
    return result;
  }
  const Eigen::Isometry3d T_tcp = tcp_at(touching + o.retreat_m);
  if (o.obstacle_plane && hand::HandBelowPlane(hand_, *o.obstacle_plane, T_tcp * hand_.tcp().inverse(), q)) {
    result.outcome = TrialOutcome::kBelowObstacle;
    return result;
  }
  hand::ClosingResult closing = closer->second.Close(impl_->collision_mesh, T_tcp);
  if (closing.starts_in_collision) {
    result.outcome = TrialOutcome::kStartsInCollision;
    return result;
  }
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
                double min_angle_rad) {
  for (const Grasp& k : kept) {
    const double dp = (grasp.pose_W.translation() - k.pose_W.translation()).norm();
    const double da = Eigen::AngleAxisd(k.pose_W.linear().transpose() * grasp.pose_W.linear()).angle();
    if (dp < min_distance_m && da < min_angle_rad) return false;
  }
  return true;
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
