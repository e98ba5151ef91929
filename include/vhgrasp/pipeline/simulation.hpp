#pragma once
/// \file
/// A simulated scene through the pipeline: sim::SceneSimulator renders it, pipeline::Pipeline segments it
/// and makes its touches with the scene's sim::TouchSimulator as the touch function. What vhgrasp-sim runs
/// and what the evaluation and the dataset generator repeat.

#include <cstdint>
#include <string>
#include <vector>

#include "vhgrasp/pipeline/pipeline.hpp"
#include "vhgrasp/sim/scene_simulator.hpp"

namespace vhgrasp::pipeline {

struct SimulationOptions {
  /// The simulated fingertip (its table plane is the scene's).
  sim::TouchSimulator::Options touch;
  /// Contacts keep their true normals in contacts_C (the GP uses them only with
  /// exploration.use_contact_normals).
  bool keep_true_normals = false;
  /// Measure the estimate's error after every fit from this many true-surface samples (0: do not measure),
  /// in [0, 1000000].
  int error_samples = 2000;
  void Validate() const;
};

struct SimulatedPerception {
  sim::SimulatedScene scene;                      ///< placement, camera, frame, truth (frame C)
  Estimate estimate;                              ///< S1–S3, as the pipeline made them (frame W)
  std::vector<sim::TouchOutcome> touch_outcomes;  ///< one per touch attempt, in order (frame C)
  std::vector<Contact> contacts_C;                ///< the touches made, in C (true normals if kept)
  std::vector<sim::EstimateError> errors;         ///< after 0, 1, … touches (when measured)
  std::string Report() const;
};

/// Renders the scene of `object` for `seed` and runs the pipeline's S1–S3 on it, the touches made by the
/// scene's TouchSimulator. args.seed is replaced by `seed`, args.touch_C by the simulator (args.contacts_C
/// must be empty). Throws NotFoundError (stage "S1") when S1 finds no object in the frame. Deterministic for
/// a seed, whatever args.pool; the frame is rendered on args.pool too.
SimulatedPerception PerceiveSimulatedScene(const Pipeline& pipeline, const sim::SceneSimulator& simulator,
                                           const sim::SimObject& object, std::uint64_t seed,
                                           const SimulationOptions& options, RunArgs args = {});

}  // namespace vhgrasp::pipeline
