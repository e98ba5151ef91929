#include "vhgrasp/quality/grasp_quality.hpp"

#include <algorithm>
#include <vector>

#include "core/parallel.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/hand/collision.hpp"

namespace vhgrasp::quality {
namespace {

/// Normal with σ = range/3, clamped to ±range (design §5).
double ClampedNormal(Rng& rng, double range) {
  return std::clamp(rng.Normal(0.0, range / 3.0), -range, range);
}

}  // namespace

void GraspEvaluator::Options::Validate() const {
  if (perturbations < 1) {
    throw InvalidArgument("GraspEvaluator::Options::perturbations = " + std::to_string(perturbations) +
                          "; must be >= 1");
  }
  if (!(position_range_m >= 0.0) || !(rotation_range_rad >= 0.0)) {
    throw InvalidArgument("GraspEvaluator::Options: position_range_m and rotation_range_rad must be >= 0");
  }
  if (!(max_retreat_m >= 0.0) || !(retreat_step_m > 0.0)) {
    throw InvalidArgument("GraspEvaluator::Options: max_retreat_m must be >= 0 and retreat_step_m > 0");
  }
  closer.Validate();
}

GraspEvaluator::GraspEvaluator(const hand::HandModel& hand, const hand::CollisionMesh& object,
                               const Eigen::Vector3d& centre, double lambda, Options options)
    : hand_(hand),
      object_(object),
      centre_(centre),
      lambda_(lambda),
      options_(std::move(options)),
      closer_(hand, options_.closer) {
  options_.Validate();
  if (!(lambda > 0.0))
    throw InvalidArgument("GraspEvaluator: lambda = " + FormatValue(lambda) + "; must be > 0");
}

GraspQuality GraspEvaluator::Evaluate(const Eigen::Isometry3d& T_object_tcp,
                                      const std::optional<Eigen::Vector4d>& obstacle_plane) const {
  const Options& o = options_;
  GraspQuality q;
  q.closing = closer_.Close(object_, T_object_tcp, obstacle_plane);
  if (!q.closing.starts_in_collision && !q.closing.contacts.empty()) {
    const HullQuality hull =
        HullTest(ContactWrenches(q.closing.contacts, centre_, lambda_, hand_.friction()));
    q.force_closure = hull.force_closure;
    q.epsilon = hull.epsilon;
  }
  // Perturbations about the contacts' centroid (the TCP when there are none).
  Eigen::Vector3d pivot = T_object_tcp.translation();
  if (!q.closing.contacts.empty()) {
    pivot.setZero();
    for (const auto& c : q.closing.contacts) pivot += c.point;
    pivot /= static_cast<double>(q.closing.contacts.size());
  }
  struct Outcome {
    bool closed = false;
    bool retreated = false;
    bool failed = false;
  };
  std::vector<Outcome> outcomes(static_cast<std::size_t>(o.perturbations));
  const hand::HandCollision collision(hand_, object_);
  const Eigen::VectorXd open = hand_.JointValues(hand_.Preshape(o.closer.preshape));
  const auto run = [&](int i) {
    Rng rng(o.seed, static_cast<std::uint64_t>(i));  // per-sample stream: independent of the thread count
    Eigen::Vector3d dp;
    Eigen::Vector3d dr;
    for (int a = 0; a < 3; ++a) dp(a) = ClampedNormal(rng, o.position_range_m);
    for (int a = 0; a < 3; ++a) dr(a) = ClampedNormal(rng, o.rotation_range_rad);
    Eigen::Isometry3d move = Eigen::Isometry3d::Identity();
    if (dr.norm() > 0.0) move.linear() = Eigen::AngleAxisd(dr.norm(), dr.normalized()).toRotationMatrix();
    move.translation() = pivot + dp - move.linear() * pivot;
    Eigen::Isometry3d pose = move * T_object_tcp;
    Outcome& out = outcomes[static_cast<std::size_t>(i)];
    hand::ClosingResult closing = closer_.Close(object_, pose, obstacle_plane);
    // An execution approaches along the approach direction: back off until the open hand is free, in steps,
    // then bisect the last step so the hand ends where it first touches (within a quarter millimetre), as an
    // approach that stops at the first contact force would. Only the open hand is tested while backing off.
    if (closing.starts_in_collision) {
      out.retreated = true;
      const auto backed = [&](double back) {
        Eigen::Isometry3d retreated = pose;
        retreated.translation() -= back * pose.linear().col(2);
        return retreated;
      };
      const auto blocked = [&](double back) {
        const Eigen::Isometry3d base = backed(back) * hand_.tcp().inverse();
        return collision.InCollision(base, open) ||
               (obstacle_plane && collision.BelowPlane(*obstacle_plane, base, open));
      };
      double inside = 0.0;
      for (double back = o.retreat_step_m; back <= o.max_retreat_m + 1e-12; back += o.retreat_step_m) {
        if (!blocked(back)) {
          double free = back;
          while (free - inside > 2.5e-4) {
            const double mid = 0.5 * (inside + free);
            (blocked(mid) ? inside : free) = mid;
          }
          closing = closer_.Close(object_, backed(free), obstacle_plane);
          break;
        }
        inside = back;
      }
    }
    if (closing.starts_in_collision) {
      out.failed = true;
      return;
    }
    if (closing.contacts.empty()) return;
    out.closed = LinearProgramTest(ContactWrenches(closing.contacts, centre_, lambda_, hand_.friction()));
  };
  detail::ParallelFor(o.perturbations, o.threads, [&](int, long long i) { run(static_cast<int>(i)); });
  q.samples = o.perturbations;
  for (const Outcome& out : outcomes) {
    q.closed += out.closed;
    q.retreated += out.retreated;
    q.failed_in_collision += out.failed;
  }
  q.p_g = static_cast<double>(q.closed) / q.samples;
  return q;
}

}  // namespace vhgrasp::quality
