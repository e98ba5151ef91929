#include "vhgrasp/planning/surface_planner.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "planning/collect.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"

namespace vhgrasp::planning {

std::string PlannerResult::Report() const {
  std::ostringstream o;
  o << grasps.size() << " grasps kept of " << attempts << " hypotheses";
  if (!outcomes.empty()) {
    o << " (";
    bool first = true;
    for (const auto& [name, n] : outcomes) {
      o << (first ? "" : ", ") << name << " " << n;
      first = false;
    }
    o << ")";
  }
  if (timings.Has("total")) o << " in " << std::lround(timings.Get("total")) << " ms";
  for (const auto& n : notes) o << "; " << n;
  return o.str();
}

void SurfacePlanner::Options::Validate() const {
  if (hypotheses < 1) {
    throw InvalidArgument("SurfacePlanner::Options::hypotheses = " + std::to_string(hypotheses) +
                          "; must be >= 1");
  }
  if (max_attempts < 1) {
    throw InvalidArgument("SurfacePlanner::Options::max_attempts = " + std::to_string(max_attempts) +
                          "; must be >= 1");
  }
  if (roll_samples < 1) {
    throw InvalidArgument("SurfacePlanner::Options::roll_samples = " + std::to_string(roll_samples) +
                          "; must be >= 1");
  }
  if (!(min_separation_m >= 0.0) || !(min_separation_rad >= 0.0)) {
    throw InvalidArgument("SurfacePlanner::Options: min_separation_m and min_separation_rad must be >= 0");
  }
  trial.Validate();
}

SurfacePlanner::SurfacePlanner(const hand::HandModel& hand, Options options)
    : hand_(hand), options_(std::move(options)) {
  options_.Validate();
  hand_.Preshape(options_.preshape);  // throws for an unknown preshape
}

PlannerResult SurfacePlanner::Plan(const TriangleMesh& mesh) const {
  const GraspTrial trial(hand_, mesh, options_.trial);
  return Plan(trial);
}

PlannerResult SurfacePlanner::Plan(const GraspTrial& trial) const {
  const Options& o = options_;
  PlannerResult result;
  ScopedTimer total(result.timings, "total");
  const TriangleMesh& mesh = trial.mesh();
  // Cumulative face areas for area-weighted sampling.
  std::vector<double> cumulative(static_cast<std::size_t>(mesh.num_faces()));
  double sum = 0.0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.col(mesh.faces(0, f)).cast<double>();
    const Eigen::Vector3d b = mesh.vertices.col(mesh.faces(1, f)).cast<double>();
    const Eigen::Vector3d c = mesh.vertices.col(mesh.faces(2, f)).cast<double>();
    sum += 0.5 * (b - a).cross(c - a).norm();
    cumulative[static_cast<std::size_t>(f)] = sum;
  }
  if (!(sum > 0.0)) throw InvalidArgument("SurfacePlanner: the mesh has zero area");

  const auto make = [&](int attempt) {
    // One random stream per surface point: point, normal and the first roll; its rolls follow evenly.
    const int point = attempt / o.roll_samples;
    const int roll_index = attempt % o.roll_samples;
    Rng rng(o.seed, static_cast<std::uint64_t>(point));
    const double pick = rng.Uniform() * sum;
    const auto it = std::lower_bound(cumulative.begin(), cumulative.end(), pick);
    const Eigen::Index f = std::min<Eigen::Index>(it - cumulative.begin(), mesh.num_faces() - 1);
    double u = rng.Uniform();
    double v = rng.Uniform();
    if (u + v > 1.0) {
      u = 1.0 - u;
      v = 1.0 - v;
    }
    const double roll0 = rng.Uniform(0.0, 2.0 * std::numbers::pi);
    const Eigen::Vector3d a = mesh.vertices.col(mesh.faces(0, f)).cast<double>();
    const Eigen::Vector3d b = mesh.vertices.col(mesh.faces(1, f)).cast<double>();
    const Eigen::Vector3d c = mesh.vertices.col(mesh.faces(2, f)).cast<double>();
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    const Eigen::Vector3d p = a + u * (b - a) + v * (c - a);
    const Eigen::Vector3d z = -n;
    const Eigen::Vector3d helper =
        std::abs(z.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
    const Eigen::Vector3d x0 = helper.cross(z).normalized();
    const double roll = roll0 + 2.0 * std::numbers::pi * roll_index / o.roll_samples;
    Eigen::Matrix3d R;
    R.col(0) = std::cos(roll) * x0 + std::sin(roll) * z.cross(x0);
    R.col(2) = z;
    R.col(1) = z.cross(R.col(0));
    return trial.Run(p, R, o.preshape, "surface");
  };
  detail::CollectInOrder(o.max_attempts, o.hypotheses, o.threads, o.min_separation_m, o.min_separation_rad,
                         make, result);
  if (static_cast<int>(result.grasps.size()) < o.hypotheses) {
    result.notes.push_back("attempt budget (max_attempts " + std::to_string(o.max_attempts) +
                           ") spent before " + std::to_string(o.hypotheses) + " grasps were found");
  }
  total.Stop();
  return result;
}

}  // namespace vhgrasp::planning
