#!/usr/bin/env bash
# Installs the dependencies, builds vhgrasp and plans grasps on the bundled sample scene.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
"$root/tools/install_deps.sh"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j "${VHGRASP_JOBS:-$(nproc)}" >/dev/null
./build/bin/vhgrasp-plan data/scenes/tabletop_box_cylinder.pcd --out build/grasps.json --export build/result.glb
