#include "vhgrasp/quality/grasp_quality.hpp"

#include <algorithm>
#include <numbers>
#include <vector>

#include "core/parallel.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"

namespace vhgrasp::quality {
namespace {

/// Normal with σ = range/3, clamped to ±range (design §5).
double ClampedNormal(Rng& rng, double range) {
  return std::clamp(rng.Normal(0.0, range / 3.0), -range, range);
}

}  // namespace

void GraspEvaluator::Options::Validate() const {
  if (perturbations < 1 || perturbations > 10000) {
    throw InvalidArgument("GraspEvaluator::Options::perturbations = " + std::to_string(perturbations) +
                          "; must be in [1, 10000]");
  }
  if (!(position_range_m >= 0.0 && position_range_m <= 0.1)) {
    throw InvalidArgument("GraspEvaluator::Options::position_range_m = " + FormatValue(position_range_m) +
                          "; must be in [0, 0.1]");
  }
  if (!(rotation_range_deg >= 0.0 && rotation_range_deg <= 90.0)) {
    throw InvalidArgument("GraspEvaluator::Options::rotation_range_deg = " + FormatValue(rotation_range_deg) +
                          "; must be in [0, 90]");
  }
  execution.Validate();
}

GraspEvaluator::GraspEvaluator(const hand::HandModel& hand, const meshing::CollisionMesh& object,
                               const Eigen::Vector3d& centre, double lambda, Options options)
    : hand_(hand),
      centre_(centre),
      lambda_(lambda),
      options_(std::move(options)),
      executor_(hand, object, options_.execution) {
  options_.Validate();
  if (!(lambda > 0.0))
    throw InvalidArgument("GraspEvaluator: lambda = " + FormatValue(lambda) + "; must be > 0");
  hand.Preshape(options_.preshape);  // throws for a preshape the hand lacks
}

GraspQuality GraspEvaluator::Evaluate(const Eigen::Isometry3d& T_object_tcp,
                                      const std::optional<Eigen::Vector4d>& table,
                                      const ThreadPool* pool) const {
  const Options& o = options_;
  GraspQuality q;
  const Execution nominal = executor_.Execute(T_object_tcp, o.preshape, table);
  q.closing = nominal.closing;
  q.stop = nominal.stop;
  q.approach_distance_m = nominal.approach_distance_m;
  if (o.nominal_hull && nominal.executed() && !q.closing.starts_in_collision && !q.closing.contacts.empty()) {
    const HullQuality hull =
        HullTest(ContactWrenches(q.closing.contacts, centre_, lambda_, hand_.friction()));
    q.force_closure = hull.force_closure;
    q.epsilon = hull.epsilon;
  }
  // Rotations about the nominal contacts' centroid (the TCP when there are none).
  Eigen::Vector3d pivot = T_object_tcp.translation();
  if (!q.closing.contacts.empty()) {
    pivot.setZero();
    for (const auto& c : q.closing.contacts) pivot += c.point;
    pivot /= static_cast<double>(q.closing.contacts.size());
  }
  struct Outcome {
    bool closed = false;
    StopReason stop = StopReason::kStartBlocked;
  };
  std::vector<Outcome> outcomes(static_cast<std::size_t>(o.perturbations));
  const double rotation_range_rad = o.rotation_range_deg * std::numbers::pi / 180.0;
  const auto run = [&](int i) {
    Rng rng(o.seed, static_cast<std::uint64_t>(i));  // per-sample stream: independent of the thread count
    Eigen::Vector3d dp;
    Eigen::Vector3d dr;
    for (int a = 0; a < 3; ++a) dp(a) = ClampedNormal(rng, o.position_range_m);
    for (int a = 0; a < 3; ++a) dr(a) = ClampedNormal(rng, rotation_range_rad);
    Eigen::Isometry3d move = Eigen::Isometry3d::Identity();
    if (dr.norm() > 0.0) move.linear() = Eigen::AngleAxisd(dr.norm(), dr.normalized()).toRotationMatrix();
    move.translation() = pivot + dp - move.linear() * pivot;
    const Execution e = executor_.Execute(move * T_object_tcp, o.preshape, table);
    Outcome& out = outcomes[static_cast<std::size_t>(i)];
    out.stop = e.stop;
    if (!e.executed() || e.closing.starts_in_collision || e.closing.contacts.empty()) return;
    out.closed = LinearProgramTest(ContactWrenches(e.closing.contacts, centre_, lambda_, hand_.friction()));
  };
  detail::ParallelFor(pool, o.perturbations, [&](int, long long i) { run(static_cast<int>(i)); });
  q.samples = o.perturbations;
  for (const Outcome& out : outcomes) {
    q.closed += out.closed;
    q.failed_in_collision += out.stop == StopReason::kStartBlocked;
    q.stopped_by_table += out.stop == StopReason::kTable;
    q.overshot += out.stop == StopReason::kOvershoot;
  }
  q.p_g = static_cast<double>(q.closed) / q.samples;
  return q;
}

}  // namespace vhgrasp::quality
