#!/usr/bin/env bash
# Installs the dependencies, builds vhgrasp, plans grasps on a bundled simulated scene (a drill-like tool seen by a
# head camera, plus two touches) and scores the plan on the scene's true mesh.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
"$root/tools/install_deps.sh"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j "${VHGRASP_JOBS:-$(nproc)}" >/dev/null
./build/bin/vhgrasp-plan data/scenes/sim_drill_001.pcd --contacts data/scenes/sim_drill_001_touches.csv \
  --top 5 --out build/grasps.json --export build/result.glb
./build/bin/vhgrasp-quality data/objects/drill_001.ply --grasps build/grasps.json \
  --truth data/scenes/sim_drill_001_truth.json --top 5
