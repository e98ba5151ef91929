#include "vhgrasp/pipeline/simulation.hpp"

#include <optional>
#include <sstream>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp::pipeline {

void SimulationOptions::Validate() const {
  touch.Validate();
  if (error_samples < 0 || error_samples > 1'000'000) {
    throw InvalidArgument("SimulationOptions::error_samples = " + std::to_string(error_samples) +
                          "; must be in [0, 1000000]");
  }
}

SimulatedPerception PerceiveSimulatedScene(const Pipeline& pipeline, const sim::SceneSimulator& simulator,
                                           const sim::SimObject& object, std::uint64_t seed,
                                           const SimulationOptions& options, RunArgs args) {
  options.Validate();
  if (!args.contacts_C.empty()) {
    throw InvalidArgument("PerceiveSimulatedScene: a simulated scene starts with no touches; got " +
                          std::to_string(args.contacts_C.size()));
  }
  SimulatedPerception p;
  p.scene = simulator.Run(object, seed, args.pool);
  const sim::TouchSimulator toucher = sim::SceneTouchSimulator(p.scene, options.touch);
  std::optional<sim::EstimateErrorMeter> meter;
  if (options.error_samples > 0) meter.emplace(p.scene, options.error_samples, seed);
  args.seed = seed;
  args.touch_C = [&](const exploration::TouchTarget& target_C) -> std::optional<Contact> {
    p.touch_outcomes.push_back(toucher.Touch(target_C));
    const sim::TouchOutcome& t = p.touch_outcomes.back();
    if (t.result != sim::TouchResult::kTouched) return std::nullopt;
    return t.contact;
  };
  if (meter) {
    const auto outer = args.on_fit;
    args.on_fit = [&, outer](int touches, const gpis::Model& model, const TriangleMesh& mesh_W,
                             const Eigen::Isometry3d& T_CW) {
      p.errors.push_back(meter->Measure(touches, mesh_W, T_CW));
      if (outer) outer(touches, model, mesh_W, T_CW);
    };
  }
  p.estimate = pipeline.Perceive(p.scene.frame.cloud_C, args);
  // The touches as the simulator made them (true normals), in C; the estimate keeps what the GP saw.
  for (std::size_t i = 0; i < p.touch_outcomes.size(); ++i) {
    const sim::TouchOutcome& t = p.touch_outcomes[i];
    if (t.result != sim::TouchResult::kTouched) continue;
    Contact c = t.contact;
    if (!options.keep_true_normals) c.normal.reset();
    p.contacts_C.push_back(c);
  }
  return p;
}

std::string SimulatedPerception::Report() const {
  std::ostringstream o;
  o.precision(4);
  o << scene.Report() << "; S1 kept " << estimate.scene.object_W.size() << " object points; "
    << estimate.exploration.Report();
  for (const sim::EstimateError& e : errors) {
    o << "; after " << e.touches << " touch(es): unseen side " << e.unseen_mean_m * 1000.0 << " mm, whole "
      << e.all_mean_m * 1000.0 << " mm from the estimate";
  }
  return o.str();
}

}  // namespace vhgrasp::pipeline
