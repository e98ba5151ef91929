#include "vhgrasp/planning/surface_planner.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "planning/collect.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"

namespace vhgrasp::planning {

std::string PlannerResult::Report() const {
  std::ostringstream o;
  o << grasps.size() << " grasps kept of " << attempts << " hypotheses, " << closed << " closed";
  if (!outcomes.empty()) {
    o << " (";
    bool first = true;
    for (const auto& [name, n] : outcomes) {
      o << (first ? "" : ", ") << name << " " << n;
      first = false;
    }
    o << ")";
  }
  if (!kept_by_preshape.empty()) {
    o << "; kept per preshape:";
    for (const auto& [name, n] : kept_by_preshape) o << " " << name << " " << n;
  }
  if (timings.Has("total")) o << " in " << std::lround(timings.Get("total")) << " ms";
  for (const auto& n : notes) o << "; " << n;
  return o.str();
}

void SurfacePlanner::Options::Validate() const {
  const auto at_least = [](const char* name, int value, int least) {
    if (value < least) {
      throw InvalidArgument(std::string("SurfacePlanner::Options::") + name + " = " + std::to_string(value) +
                            "; must be >= " + std::to_string(least));
    }
  };
  const auto at_least_one = [&](const char* name, int value) { at_least(name, value, 1); };
  at_least_one("hypotheses", hypotheses);
  at_least_one("max_attempts", max_attempts);
  at_least_one("max_closings", max_closings);
  at_least("extra_closings", extra_closings, 0);
  at_least("enough_grasps", enough_grasps, 0);
  at_least_one("roll_samples", roll_samples);
  const auto within = [](const char* name, double value, double lo, double hi) {
    if (!(value >= lo && value <= hi)) {
      throw InvalidArgument(std::string("SurfacePlanner::Options::") + name + " = " + FormatValue(value) +
                            "; must be in [" + FormatValue(lo) + ", " + FormatValue(hi) + "]");
    }
  };
  within("top_fraction", top_fraction, 0.0, 1.0);
  within("top_tilt_max_deg", top_tilt_max_deg, 0.0, 60.0);
  within("refine_fraction", refine_fraction, 0.0, 1.0);
  within("refine_below_yield", refine_below_yield, 0.0, 1.0);
  within("refine_distance_m", refine_distance_m, 0.0, 0.1);
  within("refine_angle_deg", refine_angle_deg, 0.0, 90.0);
  if (!(min_separation_m >= 0.0) || !(min_separation_rad >= 0.0)) {
    throw InvalidArgument("SurfacePlanner::Options: min_separation_m and min_separation_rad must be >= 0");
  }
  if (reach) reach->Validate();
  trial.Validate();
}

namespace {

/// The estimate's footprint on the table: the xy centre and principal axes of its vertices above z = 0, the
/// extents along them, and the height halfway up.
struct Footprint {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  Eigen::Vector2d major = Eigen::Vector2d::UnitX();
  Eigen::Vector2d minor = Eigen::Vector2d::UnitY();
  Eigen::Vector2d lo = Eigen::Vector2d::Zero();  ///< extents along (major, minor) from the centre
  Eigen::Vector2d hi = Eigen::Vector2d::Zero();
  double mid_z = 0.0;
};

Footprint FootprintOf(const TriangleMesh& mesh) {
  Footprint f;
  std::vector<Eigen::Vector3d> points;
  double top = 0.0;
  for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v) {
    const Eigen::Vector3d p = mesh.vertices.col(v).cast<double>();
    if (p.z() < 0.0) continue;
    points.push_back(p);
    top = std::max(top, p.z());
  }
  if (points.empty()) return f;
  for (const auto& p : points) f.centre += p.head<2>();
  f.centre /= static_cast<double>(points.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& p : points) cov += (p.head<2>() - f.centre) * (p.head<2>() - f.centre).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  f.major = eig.eigenvectors().col(1).normalized();
  f.minor = Eigen::Vector2d(-f.major.y(), f.major.x());
  f.lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  f.hi = -f.lo;
  for (const auto& p : points) {
    const Eigen::Vector2d d = p.head<2>() - f.centre;
    const Eigen::Vector2d uv(d.dot(f.major), d.dot(f.minor));
    f.lo = f.lo.cwiseMin(uv);
    f.hi = f.hi.cwiseMax(uv);
  }
  f.mid_z = 0.5 * top;
  return f;
}

}  // namespace

SurfacePlanner::SurfacePlanner(const hand::HandModel& hand, Options options)
    : hand_(hand), options_(std::move(options)) {
  options_.Validate();
  preshapes_ = options_.preshapes;
  if (preshapes_.empty()) {
    for (const auto& [name, values] : hand_.preshapes()) preshapes_.push_back(name);
  }
  for (const std::string& name : preshapes_) hand_.Preshape(name);  // throws for an unknown preshape
  roll_period_ = HandRollPeriod(hand_);
}

PlannerResult SurfacePlanner::Plan(const TriangleMesh& mesh, const ThreadPool* pool) const {
  const GraspTrial trial(hand_, mesh, options_.trial);
  return Plan(trial, pool);
}

PlannerResult SurfacePlanner::Plan(const GraspTrial& trial, const ThreadPool* pool) const {
  const Options& o = options_;
  PlannerResult result;
  ScopedTimer total(result.timings, "total");
  const TriangleMesh& mesh = trial.mesh();
  // Cumulative face areas for area-weighted sampling, over the faces whose approach S5 keeps.
  std::vector<double> cumulative(static_cast<std::size_t>(mesh.num_faces()));
  double sum = 0.0;
  double all = 0.0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.col(mesh.faces(0, f)).cast<double>();
    const Eigen::Vector3d b = mesh.vertices.col(mesh.faces(1, f)).cast<double>();
    const Eigen::Vector3d c = mesh.vertices.col(mesh.faces(2, f)).cast<double>();
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const double area = 0.5 * n.norm();
    all += area;
    if (area > 0.0 && (!o.reach || o.reach->Reachable(-n / n.norm()))) sum += area;
    cumulative[static_cast<std::size_t>(f)] = sum;
  }
  if (!(all > 0.0)) throw InvalidArgument("SurfacePlanner: the mesh has zero area");
  if (!(sum > 0.0)) {
    result.notes.push_back("no face of the estimate can be approached within S5's reach limits");
    total.Stop();
    return result;
  }
  // The footprint on the table for top-down hypotheses: centre and principal axes of the estimate's vertices
  // above the table, projected on xy; they need a reachable straight-down approach.
  const Footprint footprint = FootprintOf(mesh);
  const bool top_reachable = !o.reach || o.reach->Reachable(-Eigen::Vector3d::UnitZ());
  const double top_fraction = top_reachable ? o.top_fraction : 0.0;
  const int variants = o.roll_samples;
  const auto npre = static_cast<std::uint64_t>(preshapes_.size());
  // The top share of each block of hypotheses (the one a point's first roll falls in decides for all its
  // rolls). Adapted between blocks to the two kinds' yields so far: on a low object side hypotheses rarely
  // clear the table, on a tall one top hypotheses rarely close on anything.
  std::vector<double> share{top_fraction};
  const bool adapt = o.adaptive_top_fraction && top_fraction > 0.0 && top_fraction < 1.0;
  enum Kind : char { kSide, kTop, kRefine };
  std::vector<char> kind(static_cast<std::size_t>(o.max_attempts), kSide);
  int closed_top = 0, closed_side = 0, kept_top = 0, kept_side = 0, closed_refine = 0, kept_refine = 0;
  // Per block: whether its hypotheses may refine kept grasps (the fresh ones' yield so far is low).
  std::vector<char> refine_on{0};
  const auto after_block = [&](int begin, const std::vector<TrialOutcome>& outcomes) {
    for (std::size_t i = 0; i < outcomes.size(); ++i) {
      const char k = kind[static_cast<std::size_t>(begin) + i];
      const bool closed = detail::Closed(outcomes[i]), kept = outcomes[i] == TrialOutcome::kAccepted;
      if (k == kRefine) {
        closed_refine += closed ? 1 : 0;
        kept_refine += kept ? 1 : 0;
        continue;
      }
      if (closed) ++(k == kTop ? closed_top : closed_side);
      if (kept) ++(k == kTop ? kept_top : kept_side);
    }
    const int fresh_closed = closed_top + closed_side;
    refine_on.push_back(fresh_closed >= detail::kCollectBlock &&
                                kept_top + kept_side < o.refine_below_yield * fresh_closed
                            ? 1
                            : 0);
    if (!adapt) {
      share.push_back(top_fraction);
      return;
    }
    // Each kind's yield per closing, with one success and one failure assumed (Laplace), so that neither
    // starts at zero; its share in proportion, kept within [0.1, 0.9] so that both go on being tried.
    const double top_yield = (kept_top + 1.0) / (closed_top + 2.0);
    const double side_yield = (kept_side + 1.0) / (closed_side + 2.0);
    share.push_back(std::clamp(top_yield / (top_yield + side_yield), 0.1, 0.9));
  };
  const auto make = [&](int attempt) {
    // One random stream per surface point: point, normal, the first roll and the first preshape; its other
    // rolls follow evenly, each with the next preshape.
    const int point = attempt / variants;
    const int k = attempt % variants;
    Rng rng(o.seed, static_cast<std::uint64_t>(point));
    const auto first_block = static_cast<std::size_t>(point * variants / detail::kCollectBlock);
    const double pick_kind = rng.Uniform();
    // The grasps kept before this hypothesis's block (result.grasps changes only between blocks).
    const std::vector<Grasp>& kept = result.grasps;
    const auto block = static_cast<std::size_t>(attempt / detail::kCollectBlock);
    if (!kept.empty() && o.refine_fraction > 0.0 && refine_on[std::min(block, refine_on.size() - 1)] != 0) {
      // Its own stream: a point's rolls may refine different grasps.
      Rng near(o.seed ^ 0x5eed0f1e5ull, static_cast<std::uint64_t>(attempt));
      if (near.Uniform() < o.refine_fraction) {
        kind[static_cast<std::size_t>(attempt)] = kRefine;
        const Grasp& g =
            kept[static_cast<std::size_t>(near.UniformInt(0, static_cast<std::int64_t>(kept.size()) - 1))];
        const Eigen::Matrix3d R0 = g.pose_W.linear();
        const double angle = near.Uniform(0.0, 2.0 * std::numbers::pi);
        const double shift = o.refine_distance_m * near.Uniform(0.3, 1.0);
        const double a = o.refine_angle_deg * std::numbers::pi / 180.0;
        const double turn = near.Uniform(-a, a);
        const double tilt = near.Uniform(-a, a);
        const Eigen::Vector3d target =
            g.pose_W.translation() + shift * (std::cos(angle) * R0.col(0) + std::sin(angle) * R0.col(1));
        const Eigen::Matrix3d R = R0 * Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                                  Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).toRotationMatrix();
        return trial.Run(target, R, g.preshape, g.planner);
      }
    }
    const bool top = pick_kind < share[std::min(first_block, share.size() - 1)];
    kind[static_cast<std::size_t>(attempt)] = top ? kTop : kSide;
    if (top) {
      const double s = rng.Uniform(footprint.lo.x(), footprint.hi.x());
      const double t = 0.2 * rng.Uniform(footprint.lo.y(), footprint.hi.y());
      const double tilt = rng.Uniform(-o.top_tilt_max_deg, o.top_tilt_max_deg) * std::numbers::pi / 180.0;
      const auto first = static_cast<std::uint64_t>(rng.UniformInt(0, static_cast<std::int64_t>(npre) - 1));
      const Eigen::Vector2d xy = footprint.centre + s * footprint.major + t * footprint.minor;
      const Eigen::Vector3d target(xy.x(), xy.y(), footprint.mid_z);
      // Straight down, the first roll closing across the footprint (the fingers' y along its minor axis), the
      // others following; then tilted about the hand's x, the axis its fingers curl about, so one side of the
      // hand (the fingers or the thumb: the tilt is signed) comes lower. A five-finger hand's thumb is
      // shorter than its fingers: level, the fingertips reach the table beside a low object while the thumb
      // is still above it, and a few degrees of tilt let both meet it (a 1.9 cm box: 5–15°).
      const Eigen::Vector3d down = -Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d y0(footprint.minor.x(), footprint.minor.y(), 0.0);
      const double roll = 2.0 * std::numbers::pi * k / (variants * roll_period_);
      Eigen::Matrix3d R;
      R.col(2) = down;
      R.col(1) = std::cos(roll) * y0 + std::sin(roll) * down.cross(y0);
      R.col(0) = R.col(1).cross(down);
      R = R * Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).toRotationMatrix();
      return trial.Run(target, R, preshapes_[(first + static_cast<std::uint64_t>(k)) % npre], "top");
    }
    const double pick = rng.Uniform() * sum;
    const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), pick);
    const Eigen::Index f = std::min<Eigen::Index>(it - cumulative.begin(), mesh.num_faces() - 1);
    double u = rng.Uniform();
    double v = rng.Uniform();
    if (u + v > 1.0) {
      u = 1.0 - u;
      v = 1.0 - v;
    }
    const double roll0 = rng.Uniform(0.0, 2.0 * std::numbers::pi);
    const auto preshape0 = static_cast<std::uint64_t>(rng.UniformInt(0, static_cast<std::int64_t>(npre) - 1));
    const Eigen::Vector3d a = mesh.vertices.col(mesh.faces(0, f)).cast<double>();
    const Eigen::Vector3d b = mesh.vertices.col(mesh.faces(1, f)).cast<double>();
    const Eigen::Vector3d c = mesh.vertices.col(mesh.faces(2, f)).cast<double>();
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    const Eigen::Vector3d p = a + u * (b - a) + v * (c - a);
    const Eigen::Vector3d z = -n;
    const Eigen::Vector3d helper =
        std::abs(z.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
    const Eigen::Vector3d x0 = helper.cross(z).normalized();
    const double roll = roll0 + 2.0 * std::numbers::pi * k / (variants * roll_period_);
    Eigen::Matrix3d R;
    R.col(0) = std::cos(roll) * x0 + std::sin(roll) * z.cross(x0);
    R.col(2) = z;
    R.col(1) = z.cross(R.col(0));
    const std::string& preshape = preshapes_[(preshape0 + static_cast<std::uint64_t>(k)) % npre];
    return trial.Run(p, R, preshape, "surface");
  };
  // Extra closings only where the hand can span the estimate's footprint across its narrower side: a hand
  // that cannot (the 8 cm jaw on a 10 cm can) finds nothing in them, and the validation run of that hand
  // took 1.7 times as long for the same candidates.
  const double width = footprint.hi.y() - footprint.lo.y();
  const double aperture = HandAperture(hand_);
  const bool spannable = width <= aperture;
  const detail::ClosingBudget budget{o.max_closings, spannable ? o.extra_closings : 0,
                                     std::min(o.enough_grasps, o.hypotheses)};
  detail::CollectInOrder(o.max_attempts, o.hypotheses, pool, o.min_separation_m, o.min_separation_rad,
                         roll_period_, make, result, budget, after_block);
  if (roll_period_ == 2) {
    result.notes.push_back(
        std::to_string(o.roll_samples) +
        " rolls over half a turn: a half-turn about the approach leaves the hand unchanged");
  }
  if (adapt && share.size() > 1) {
    std::ostringstream note;
    note.precision(2);
    note << "top share " << top_fraction << " -> " << share.back() << " (closed top " << closed_top
         << ", side " << closed_side << "; kept top " << kept_top << ", side " << kept_side << ")";
    result.notes.push_back(note.str());
  }
  if (closed_refine > 0) {
    result.notes.push_back("refined kept grasps: " + std::to_string(closed_refine) + " closed, " +
                           std::to_string(kept_refine) + " kept");
  }
  const bool extended = result.closed > o.max_closings;
  if (extended) {
    result.notes.push_back("fewer than " + std::to_string(budget.enough) + " grasps after max_closings " +
                           std::to_string(o.max_closings) + ": " +
                           std::to_string(result.closed - o.max_closings) +
                           " extra closings (extra_closings " + std::to_string(o.extra_closings) + ")");
  } else if (!spannable && o.extra_closings > 0 && result.closed >= o.max_closings &&
             static_cast<int>(result.grasps.size()) < budget.enough) {
    std::ostringstream note;
    note.precision(3);
    note << "no extra closings: the estimate's footprint is " << width * 100.0
         << " cm across, wider than the hand's aperture " << aperture * 100.0 << " cm";
    result.notes.push_back(note.str());
  }
  if (static_cast<int>(result.grasps.size()) < o.hypotheses) {
    const bool closings_spent = budget.Spent(result.closed, static_cast<int>(result.grasps.size()));
    result.notes.push_back(
        closings_spent ? "closing budget (max_closings " + std::to_string(o.max_closings) +
                             (extended ? " + extra_closings " + std::to_string(o.extra_closings) : "") +
                             ") spent before " + std::to_string(o.hypotheses) + " grasps were found"
                       : "attempt budget (max_attempts " + std::to_string(o.max_attempts) +
                             ") spent before " + std::to_string(o.hypotheses) + " grasps were found");
  }
  total.Stop();
  return result;
}

}  // namespace vhgrasp::planning
