#include "vhgrasp/exploration/touch_explorer.hpp"

#include <sstream>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp::exploration {

void TouchExplorer::Options::Validate() const {
  if (touches < 0 || touches > 20) {
    throw InvalidArgument("TouchExplorer::Options::touches = " + std::to_string(touches) +
                          "; must be in [0, 20]");
  }
  if (max_attempts_per_touch < 1) {
    throw InvalidArgument("TouchExplorer::Options::max_attempts_per_touch = " +
                          std::to_string(max_attempts_per_touch) + "; must be >= 1");
  }
  planner.Validate();
  gpis.Validate();
  meshing.Validate();
}

TouchExplorer::TouchExplorer() : TouchExplorer(Options{}) {}
TouchExplorer::TouchExplorer(Options options) : options_(std::move(options)) { options_.Validate(); }

int ExplorationResult::misses() const {
  int m = 0;
  for (const TouchAttempt& a : attempts) m += a.contact ? 0 : 1;
  return m;
}

ExplorationResult TouchExplorer::Run(const PointCloud& visual, const PointCloud& observed,
                                     const Eigen::Vector3d& sensor_origin,
                                     const std::optional<Eigen::Vector4d>& table_plane,
                                     const std::vector<Contact>& earlier, const TouchFunction& touch,
                                     const std::vector<gpis::FreeSpacePoint>& free_space,
                                     const PointCloud& completion, const ThreadPool* pool) const {
  const Options& o = options_;
  ExplorationResult r;
  r.contacts = earlier;
  const gpis::Gpis gp(o.gpis);
  // The variance on the mesh is what the touch planner reads: computed only for the fits it plans on.
  meshing::MarchingCubes::Options planned = o.meshing;
  meshing::MarchingCubes::Options last = o.meshing;
  last.vertex_variance = false;
  const meshing::MarchingCubes mc_planned(planned);
  const meshing::MarchingCubes mc_last(last);
  const TouchPlanner planner(o.planner);
  const auto fit = [&] {
    {
      ScopedTimer t(r.timings, "fit");
      r.model.emplace(gp.Fit(visual, r.contacts, free_space, completion));
    }
    {
      ScopedTimer t(r.timings, "mesh");
      const bool plan_follows = static_cast<int>(r.contacts.size() - earlier.size()) < o.touches;
      r.mesh = (plan_follows ? mc_planned : mc_last).Run(*r.model, pool).mesh;
    }
    if (o.on_fit) o.on_fit(static_cast<int>(r.contacts.size() - earlier.size()), *r.model, r.mesh);
  };
  fit();
  for (int k = 0; k < o.touches; ++k) {
    std::vector<TouchTarget> targets;
    {
      ScopedTimer t(r.timings, "plan");
      targets = planner.Plan(*r.model, r.mesh, observed, r.contacts, sensor_origin, table_plane);
    }
    if (targets.empty()) {
      r.notes.push_back("touch " + std::to_string(k + 1) +
                        ": no target qualifies on the unseen side; stopped");
      break;
    }
    std::optional<Contact> made;
    const int tries = std::min<int>(o.max_attempts_per_touch, static_cast<int>(targets.size()));
    for (int i = 0; i < tries && !made; ++i) {
      std::optional<Contact> c;
      {
        ScopedTimer t(r.timings, "touch");
        c = touch(targets[static_cast<std::size_t>(i)]);
      }
      r.attempts.push_back({k, targets[static_cast<std::size_t>(i)], c});
      made = c;
    }
    if (!made) {
      r.notes.push_back("touch " + std::to_string(k + 1) + ": " + std::to_string(tries) +
                        " targets tried, all missed; stopped");
      break;
    }
    if (!o.use_contact_normals) made->normal.reset();
    r.contacts.push_back(*made);
    fit();
  }
  return r;
}

std::string ExplorationResult::Report() const {
  std::ostringstream o;
  const std::size_t made = attempts.size() - static_cast<std::size_t>(misses());
  o << "S2: " << made << " touch(es) made, " << misses() << " target(s) missed; " << mesh.num_faces()
    << " faces in the final surface; fit " << timings.Get("fit") << " ms, mesh " << timings.Get("mesh")
    << " ms, plan " << timings.Get("plan") << " ms, touch " << timings.Get("touch") << " ms";
  for (const std::string& n : notes) o << "; " << n;
  return o.str();
}

}  // namespace vhgrasp::exploration
