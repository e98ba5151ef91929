#pragma once
// Helpers for tests that simulate scenes.

#include "vhgrasp/sim/scene_simulator.hpp"

namespace vhgrasp::testing {

/// A 320 × 240 camera with the default one's field of view: a quarter of the rays, for quick scenes.
inline void UseQuarterVgaCamera(sim::SceneSimulator::Options& o) {
  o.camera.camera.width = 320;
  o.camera.camera.height = 240;
  o.camera.camera.fx = o.camera.camera.fy = 262.5;
  o.camera.camera.cx = 159.5;
  o.camera.camera.cy = 119.5;
}

}  // namespace vhgrasp::testing
