#include "vhgrasp/planning/skeleton_planner.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "planning/collect.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::planning {
namespace {

struct Candidate {
  Eigen::Vector3d target;
  Eigen::Matrix3d R;
  std::string preshape;
};

/// Chains of graspable vertices: maximal paths, and cycles (cut at their lowest vertex).
std::vector<std::vector<int>> Chains(const std::vector<std::vector<int>>& adjacency,
                                     const std::vector<char>& graspable) {
  const std::size_t n = adjacency.size();
  std::vector<int> degree(n, 0);
  for (std::size_t v = 0; v < n; ++v) {
    if (!graspable[v]) continue;
    for (int w : adjacency[v]) degree[v] += graspable[static_cast<std::size_t>(w)] ? 1 : 0;
  }
  std::vector<char> used(n, 0);
  std::vector<std::vector<int>> chains;
  const auto walk = [&](int start) {
    std::vector<int> chain{start};
    used[static_cast<std::size_t>(start)] = 1;
    int at = start;
    for (;;) {
      int next = -1;
      for (int w : adjacency[static_cast<std::size_t>(at)]) {
        if (graspable[static_cast<std::size_t>(w)] && !used[static_cast<std::size_t>(w)]) {
          next = w;
          break;
        }
      }
      if (next < 0) break;
      chain.push_back(next);
      used[static_cast<std::size_t>(next)] = 1;
      at = next;
      if (degree[static_cast<std::size_t>(at)] != 2) break;
    }
    return chain;
  };
  // Branch vertices are never graspable, so every graspable vertex has at most two graspable neighbours:
  // the graspable graph is a set of paths and cycles. Paths start at their ends.
  for (std::size_t v = 0; v < n; ++v) {
    if (graspable[v] && !used[v] && degree[v] == 1) {
      std::vector<int> c = walk(static_cast<int>(v));
      if (c.size() > 1) chains.push_back(std::move(c));
    }
  }
  for (std::size_t v = 0; v < n; ++v) {  // cycles
    if (graspable[v] && !used[v] && degree[v] == 2) {
      std::vector<int> c = walk(static_cast<int>(v));
      if (c.size() > 1) {
        c.push_back(c.front());
        chains.push_back(std::move(c));
      }
    }
  }
  return chains;
}

}  // namespace

void SkeletonPlanner::Options::Validate() const {
  skeleton.Validate();
  const auto positive = [](double v, const char* name) {
    if (!(v > 0.0))
      throw InvalidArgument(std::string("SkeletonPlanner::Options::") + name + " = " + FormatValue(v) +
                            "; must be > 0");
  };
  positive(interval_m, "interval_m");
  if (!(interval_m >= 1e-3 && interval_m <= 0.2))
    throw InvalidArgument("SkeletonPlanner::Options::interval_m = " + FormatValue(interval_m) +
                          "; must be in [0.001, 0.2] m (a finer spacing only multiplies the grasp points)");
  if (!(branch_clearance_m >= 0.0)) {
    throw InvalidArgument("SkeletonPlanner::Options::branch_clearance_m = " +
                          FormatValue(branch_clearance_m) + "; must be >= 0");
  }
  if (!(precision_max_m >= 0.0) || !(power_max_m >= 0.0)) {
    throw InvalidArgument(
        "SkeletonPlanner::Options: precision_max_m and power_max_m must be >= 0 (0: from the hand)");
  }
  if (!(round_ratio >= 1.0)) {
    throw InvalidArgument("SkeletonPlanner::Options::round_ratio = " + FormatValue(round_ratio) +
                          "; must be >= 1");
  }
  if (round_directions < 1) {
    throw InvalidArgument("SkeletonPlanner::Options::round_directions = " + std::to_string(round_directions) +
                          "; must be >= 1");
  }
  if (hypotheses < 0) {
    throw InvalidArgument("SkeletonPlanner::Options::hypotheses = " + std::to_string(hypotheses) +
                          "; must be >= 0 (0: all)");
  }
  if (reach) reach->Validate();
  trial.Validate();
}

SkeletonPlanner::SkeletonPlanner(const hand::HandModel& hand, Options options)
    : hand_(hand), options_(std::move(options)) {
  options_.Validate();
  const double aperture = HandAperture(hand_);
  if (options_.precision_max_m == 0.0) options_.precision_max_m = 0.25 * aperture;
  if (options_.power_max_m == 0.0) options_.power_max_m = 0.75 * aperture;
  roll_period_ = HandRollPeriod(hand_);
}

PlannerResult SkeletonPlanner::Plan(const TriangleMesh& mesh, const ThreadPool* pool) const {
  const GraspTrial trial(hand_, mesh, options_.trial);
  return Plan(trial, nullptr, pool);
}

PlannerResult SkeletonPlanner::Plan(const GraspTrial& trial, const meshing::Skeleton* given,
                                    const ThreadPool* pool) const {
  const Options& o = options_;
  PlannerResult result;
  ScopedTimer total(result.timings, "total");
  meshing::Skeleton computed;
  if (given == nullptr) {
    ScopedTimer t(result.timings, "skeleton");
    computed = meshing::Skeletonizer(o.skeleton).Run(trial.mesh());
  }
  const meshing::Skeleton& sk = given ? *given : computed;
  const std::size_t n = static_cast<std::size_t>(sk.vertices.cols());
  const std::vector<int> degree = sk.Degrees();
  std::vector<std::vector<int>> adjacency(n);
  for (const auto& [a, b] : sk.edges) {
    adjacency[static_cast<std::size_t>(a)].push_back(b);
    adjacency[static_cast<std::size_t>(b)].push_back(a);
  }
  std::vector<char> graspable(n, 1);
  int branches = 0;
  for (std::size_t b = 0; b < n; ++b) {
    if (degree[b] <= 2) continue;
    ++branches;
    for (std::size_t v = 0; v < n; ++v) {
      if ((sk.vertices.col(static_cast<Eigen::Index>(v)) - sk.vertices.col(static_cast<Eigen::Index>(b)))
              .norm() < std::max(o.branch_clearance_m, 1e-9)) {
        graspable[v] = 0;
      }
    }
  }
  const std::vector<std::vector<int>> chains = Chains(adjacency, graspable);

  const auto preshape_or_open = [&](const std::string& name) {
    if (hand_.preshapes().count(name) != 0) return name;
    result.notes.push_back("hand '" + hand_.name() + "' has no preshape '" + name + "': using 'open'");
    return std::string("open");
  };
  const std::string precision = preshape_or_open(o.precision_preshape);
  const std::string power = preshape_or_open(o.power_preshape);

  std::vector<Candidate> candidates;
  int sections = 0;
  int too_thick = 0;
  int too_few_points = 0;
  for (const std::vector<int>& chain : chains) {
    std::vector<double> arc{0.0};
    for (std::size_t k = 1; k < chain.size(); ++k) {
      arc.push_back(arc.back() + (sk.vertices.col(chain[k]) - sk.vertices.col(chain[k - 1])).norm());
    }
    const double length = arc.back();
    if (!(length > 0.0)) continue;
    std::vector<double> stations;
    if (length < o.interval_m) {
      stations.push_back(0.5 * length);
    } else {
      for (double s = 0.5 * o.interval_m; s <= length; s += o.interval_m) stations.push_back(s);
    }
    std::vector<int> mapped;
    for (int v : chain) {
      const auto& m = sk.mapped[static_cast<std::size_t>(v)];
      mapped.insert(mapped.end(), m.begin(), m.end());
    }
    for (const double s : stations) {
      const std::size_t k =
          static_cast<std::size_t>(std::upper_bound(arc.begin(), arc.end(), s) - arc.begin());
      const std::size_t seg = std::clamp<std::size_t>(k, 1, chain.size() - 1);
      const Eigen::Vector3d a = sk.vertices.col(chain[seg - 1]);
      const Eigen::Vector3d b = sk.vertices.col(chain[seg]);
      const double along = arc[seg] > arc[seg - 1] ? (s - arc[seg - 1]) / (arc[seg] - arc[seg - 1]) : 0.0;
      const Eigen::Vector3d p = a + std::clamp(along, 0.0, 1.0) * (b - a);
      const Eigen::Vector3d t = (b - a).normalized();
      const double slab = std::max(0.5 * o.interval_m, 0.006);
      const Eigen::Vector3d helper =
          std::abs(t.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
      const Eigen::Vector3d b1 = helper.cross(t).normalized();
      const Eigen::Vector3d b2 = t.cross(b1);
      std::vector<Eigen::Vector2d> uv;
      for (int i : mapped) {
        const Eigen::Vector3d d = sk.surface_points.col(i) - p;
        if (std::abs(d.dot(t)) <= slab) uv.emplace_back(d.dot(b1), d.dot(b2));
      }
      if (uv.size() < 8) {
        // Few of the chain's own surface points lie in the slab (the flow maps a thick part's rim to its
        // chain's ends): take every surface point in the slab within reach of the hand instead.
        uv.clear();
        for (Eigen::Index i = 0; i < sk.surface_points.cols(); ++i) {
          const Eigen::Vector3d d = sk.surface_points.col(i) - p;
          const double along = d.dot(t);
          if (std::abs(along) <= slab && (d - along * t).norm() <= o.power_max_m) {
            uv.emplace_back(d.dot(b1), d.dot(b2));
          }
        }
      }
      ++sections;
      if (uv.size() < 8) {
        ++too_few_points;
        continue;
      }
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      for (const auto& q : uv) mean += q;
      mean /= static_cast<double>(uv.size());
      Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
      for (const auto& q : uv) cov += (q - mean) * (q - mean).transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
      const Eigen::Vector2d major2 = eig.eigenvectors().col(1);
      const Eigen::Vector2d minor2 = eig.eigenvectors().col(0);
      double lo1 = std::numeric_limits<double>::infinity(), hi1 = -lo1, lo2 = lo1, hi2 = -lo1;
      for (const auto& q : uv) {
        lo1 = std::min(lo1, q.dot(major2));
        hi1 = std::max(hi1, q.dot(major2));
        lo2 = std::min(lo2, q.dot(minor2));
        hi2 = std::max(hi2, q.dot(minor2));
      }
      const double thickness = hi2 - lo2;
      const double ratio =
          thickness > 0.0 ? (hi1 - lo1) / thickness : std::numeric_limits<double>::infinity();
      std::string preshape;
      if (thickness < o.precision_max_m) {
        preshape = precision;
      } else if (thickness < o.power_max_m) {
        preshape = power;
      } else {
        ++too_thick;
        continue;
      }
      const Eigen::Vector3d centre = p + mean.x() * b1 + mean.y() * b2;
      const Eigen::Vector3d e1 = major2.x() * b1 + major2.y() * b2;
      const Eigen::Vector3d e2 = minor2.x() * b1 + minor2.y() * b2;
      std::vector<std::pair<Eigen::Vector3d, std::string>> approaches;
      if (ratio < o.round_ratio) {
        for (int k2 = 0; k2 < o.round_directions; ++k2) {
          const double th = 2.0 * std::numbers::pi * k2 / o.round_directions;
          approaches.emplace_back(-(std::cos(th) * e1 + std::sin(th) * e2), preshape);
        }
      } else {
        approaches.emplace_back(e1, preshape);
        approaches.emplace_back(-e1, preshape);
        // Across the major extent too, when the hand spans it: a part lying on the table has its minor axis
        // up, and approaching along it (from above) is often the only approach that clears the table.
        const double width = hi1 - lo1;
        if (width < o.power_max_m) {
          const std::string across = width < o.precision_max_m ? precision : power;
          approaches.emplace_back(e2, across);
          approaches.emplace_back(-e2, across);
        }
      }
      for (const auto& [z, shape] : approaches) {
        if (o.reach && !o.reach->Reachable(z)) continue;  // S5 would drop it
        for (const double sign : {1.0, -1.0}) {
          if (sign < 0.0 && roll_period_ == 2) continue;  // the half-turn of the grasp just made
          Candidate c;
          c.target = centre;
          c.R.col(2) = z;
          c.R.col(1) = sign * z.cross(t).normalized();
          c.R.col(0) = c.R.col(1).cross(z);
          c.preshape = shape;
          candidates.push_back(std::move(c));
        }
      }
    }
  }
  {
    ScopedTimer t(result.timings, "hypotheses");
    const auto make = [&](int i) {
      const Candidate& c = candidates[static_cast<std::size_t>(i)];
      return trial.Run(c.target, c.R, c.preshape, "skeleton");
    };
    detail::CollectInOrder(static_cast<int>(candidates.size()), o.hypotheses, pool, o.min_separation_m,
                           o.min_separation_rad, roll_period_, make, result);
  }
  result.notes.push_back(
      "skeleton " + std::to_string(n) + " vertices (" + std::to_string(branches) + " branches, " +
      std::to_string(chains.size()) + " graspable chains) from " + std::to_string(sk.skeletonized_faces) +
      " faces; " + std::to_string(sections) + " cross-sections (" + std::to_string(too_thick) +
      " too thick, " + std::to_string(too_few_points) + " with too few points)" +
      (given ? std::string()
             : "; skeletonized in " + FormatFixed(result.timings.Get("skeleton"), 0) + " ms"));
  total.Stop();
  return result;
}

}  // namespace vhgrasp::planning
